# Tolerances of the metric regression gate (`tasc score --baseline ... --tolerances this file`).
# Format and semantics: docs/report.md "Regression gate".
#
# Each rule: metric (a glob over the metric key, '*' also matches '/'), direction (which way is
# better: higher, lower, or both = any move beyond tolerance fails), abs and/or rel (allowed move
# in the bad direction: max(abs, rel * |baseline|)). The FIRST matching rule decides; a baseline
# metric that no rule matches is an error, so the last rule is a catch-all.
#
# Why these numbers: the simulated study is seeded, so an unchanged tree reproduces every metric
# exactly; the tolerances only decide how large a real change may be before CI fails. They are
# set near one standard error of a 50-user cell (success rate: sqrt(0.9 * 0.1 / 50) = 0.04;
# inputs and times: a coefficient of variation near 0.3 gives 0.3 / sqrt(50) = 4 %, doubled),
# so that a change of the user model's noise does not fail CI but a method that gets clearly
# worse does. Scene metrics are deterministic (oracle replies, given masks): losing one scene of
# ten per object count (0.1) fails.
#
# Directions: TASC's metrics and the graph metrics are directional (a move the bad way beyond the
# tolerance is REGRESSED; a move the good way passes). A baseline method's metrics (teleop,
# tasc-minus, vosa, maxent-ioc) have no meant direction: a move beyond the tolerance either way
# fails as CHANGED (a baseline that got "better" changed what TASC is compared against).
rules:
  - metric: "efficiency/*/tasc/success_rate"
    direction: higher
    abs: 0.05
  - metric: "efficiency/*/tasc/rotation_*"
    direction: lower
    rel: 0.12
  - metric: "efficiency/*/tasc/*"
    direction: lower
    rel: 0.08
  - metric: "efficiency/*/success_rate"
    direction: both
    abs: 0.05
  - metric: "efficiency/*/rotation_*"
    direction: both
    rel: 0.12
  - metric: "efficiency/*"
    direction: both
    rel: 0.08
  - metric: "robustness/*/rel_sr"
    direction: higher
    abs: 0.05
  - metric: "robustness/*/aff_sr*"
    direction: higher
    abs: 0.05
  - metric: "robustness/*/rel_rr"
    direction: higher
    abs: 0.02
  - metric: "inference/*/accuracy_mean"
    direction: higher
    abs: 0.05
  - metric: "align/aff_sr"
    direction: higher
    abs: 0.05
  - metric: "align/residual_max_mean"
    direction: lower
    abs: 0.001
  # Anything else (a metric added later): it must not move by more than 10 %.
  - metric: "*"
    direction: both
    rel: 0.10
