rules:
  - metric: "efficiency/*/success_rate"
    direction: higher
    abs: 0.05
  - metric: "*"
    direction: both
    rel: 0.1
