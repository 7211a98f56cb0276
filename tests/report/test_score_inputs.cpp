// Reading and merging score inputs: kinds by header, row validation with line and column,
// duplicates across shards naming both files, folders searched by file name.
#include <gtest/gtest.h>

#include <cmath>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/formats.hpp"
#include "tasc/report/score_inputs.hpp"

namespace tasc {
namespace {

using test::spit;
using test::TempDir;

const std::string kTrialsHeader = csv_header_line(kTrialsColumns) + "\n";

InputError expect_input_error(const std::string& text, const std::string& source = "x.csv") {
  ScoreInputs in;
  try {
    add_score_csv(in, text, source);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError("", "", "");
}

TEST(ScoreInputs, ReadsTrialsWithEveryField) {
  ScoreInputs in;
  add_score_csv(in,
                kTrialsHeader +
                    "marker-mug,tasc,mm-00,7,keyboard,1,,12.5,0.8,40,12,0.25,0.9\n"
                    "marker-mug,teleop,mm-00,7,joystick,0,timeout,60,2.5,300,100,0,\n",
                "t.csv");
  ASSERT_EQ(in.trials.size(), 2u);
  const TrialRow& a = in.trials[0];
  EXPECT_EQ(a.task, "marker-mug");
  EXPECT_EQ(a.method, "tasc");
  EXPECT_EQ(a.seed, 7);
  EXPECT_TRUE(a.success);
  EXPECT_EQ(a.completion_time_s, 12.5);
  EXPECT_EQ(a.inputs, 40);
  EXPECT_EQ(a.rotation_inputs, 12);
  EXPECT_EQ(a.goal_accuracy, 0.9);
  EXPECT_EQ(a.line, 2u);
  EXPECT_EQ(in.trials[1].failure, "timeout");
  EXPECT_TRUE(std::isnan(in.trials[1].goal_accuracy));
  ASSERT_EQ(in.files.size(), 1u);
  EXPECT_EQ(in.files[0].kind, ScoreFileKind::kTrials);
}

TEST(ScoreInputs, ColumnsMayComeInAnyOrder) {
  ScoreInputs in;
  add_score_csv(
      in,
      "seed,task,method,scene,user_model,success,failure,completion_time_s,path_length_m,inputs,"
      "rotation_inputs,assisted_fraction,goal_accuracy\n3,banana-plate,vosa,bp-01,keyboard,1,,1,1,"
      "1,0,0,\n",
      "t.csv");
  EXPECT_EQ(in.trials.at(0).seed, 3);
  EXPECT_EQ(in.trials.at(0).method, "vosa");
}

TEST(ScoreInputs, BadCellsNameLineAndColumn) {
  struct Case {
    std::string row, field;
  };
  const Case cases[] = {
      {"mm,tasc,s,1,keyboard,1,,abc,1,1,0,0,\n", "line 2, column 'completion_time_s'"},
      {"mm,tasc,s,1,keyboard,1,,-1,1,1,0,0,\n", "line 2, column 'completion_time_s'"},
      {"mm,tasc,s,1.5,keyboard,1,,1,1,1,0,0,\n", "line 2, column 'seed'"},
      {"mm,tas,s,1,keyboard,1,,1,1,1,0,0,\n", "line 2, column 'method'"},
      {"mm,tasc,s,1,mouse,1,,1,1,1,0,0,\n", "line 2, column 'user_model'"},
      {"mm,tasc,s,1,keyboard,2,,1,1,1,0,0,\n", "line 2, column 'success'"},
      {"mm,tasc,s,1,keyboard,1,timeout,1,1,1,0,0,\n", "line 2, column 'failure'"},
      {"mm,tasc,s,1,keyboard,0,crashed,1,1,1,0,0,\n", "line 2, column 'failure'"},
      {"mm,tasc,s,1,keyboard,1,,1,1,3,4,0,\n", "line 2, column 'rotation_inputs'"},
      {"mm,tasc,s,1,keyboard,1,,1,1,3,1,1.5,\n", "line 2, column 'assisted_fraction'"},
      {"mm,tasc,s,1,keyboard,1,,1,1,3,1,0.5,nan\n", "line 2, column 'goal_accuracy'"},
      {"mm,tasc,,1,keyboard,1,,1,1,3,1,0.5,\n", "line 2, column 'scene'"},
      {"mm,tasc,s,1,keyboard,1,,1,1,3,1,0.5\n", "line 2"},  // a cell short
  };
  for (const auto& c : cases) {
    const InputError e = expect_input_error(kTrialsHeader + c.row);
    EXPECT_EQ(e.source(), "x.csv");
    EXPECT_EQ(e.field(), c.field) << c.row << e.what();
  }
}

TEST(ScoreInputs, HeadersAreRecognisedOrRejected) {
  EXPECT_EQ(expect_input_error("a,b,c\n1,2,3\n").field(), "header");
  // A trials header with a column missing, and one with an extra column.
  EXPECT_NE(std::string(expect_input_error("task,method,scene,seed,user_model\n").what())
                .find("missing column 'success'"),
            std::string::npos);
  const std::string extra =
      "task,method,scene,seed,user_model,success,failure,completion_time_s,path_length_m,inputs,"
      "rotation_inputs,assisted_fraction,goal_accuracy,bonus\n";
  EXPECT_NE(std::string(expect_input_error(extra).what()).find("unknown column 'bonus'"),
            std::string::npos);
  EXPECT_NE(std::string(expect_input_error("").what()).find("empty file"), std::string::npos);
}

TEST(ScoreInputs, RelationsScenesAndSummaryRows) {
  ScoreInputs in;
  add_score_csv(in,
                csv_header_line(kRelationsColumns) + "\n" +
                    "scene,robustness,n03-00,3,1,0.8333333333333334,1,1,0,\n"
                    "scene,robustness,n03-01,3,2,0.6666666666666667,0,0,0.5,a-place-b\n"
                    "summary,robustness,2 scenes,3,1.5,0.75,0.5,0.5,0.25,\n",
                "relations.csv");
  ASSERT_EQ(in.relations.size(), 2u);
  EXPECT_EQ(in.relations[1].missing, "a-place-b");
  EXPECT_FALSE(in.relations[1].rel_success);
  const InputError e =
      expect_input_error(csv_header_line(kRelationsColumns) + "\n" + "scene,d,s,3,1,0.8,0,1,0,\n");
  EXPECT_EQ(e.field(), "line 2, column 'aff_success'");
}

TEST(ScoreInputs, PosteriorMustBeADistribution) {
  ScoreInputs in;
  add_score_csv(in,
                "t_s,phase,grasped,p_a,p_b,argmax,true_goal,correct\n0,grasp,,0.25,0.75,b,b,1\n0."
                "05,grasp,,0.5,0.5,a,,\n",
                "infer/trial-3/posterior.csv");
  ASSERT_EQ(in.posteriors.size(), 1u);
  EXPECT_EQ(in.posteriors[0].label, "trial-3");
  EXPECT_EQ(in.posteriors[0].nodes, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(in.posteriors[0].correct, (std::vector<int>{1, -1}));
  EXPECT_EQ(expect_input_error(
                "t_s,phase,grasped,p_a,p_b,argmax,true_goal,correct\n0,grasp,,0.5,0.6,b,b,1\n")
                .field(),
            "line 2");
  EXPECT_EQ(expect_input_error(
                "t_s,phase,grasped,p_a,p_b,argmax,true_goal,correct\n0,grasp,,0.5,0.5,b,b,1\n"
                "0,grasp,,0.5,0.5,b,b,1\n")
                .field(),
            "line 3, column 't_s'");
}

TEST(ScoreInputs, InferSummaryUndefinedTimesMayBeEmptyOrNan) {
  ScoreInputs in;
  add_score_csv(in,
                "trace,graph,model,ticks,phase,counted_ticks,accuracy,first_correct_s,convergence_"
                "s,argmax_switches\n"
                "t.csv,g,tasc,10,grasp,6,0.5,0.2,nan,1\nt.csv,g,tasc,10,interaction,0,,,,0\n",
                "summary.csv");
  ASSERT_EQ(in.infer_summaries.size(), 2u);
  EXPECT_EQ(in.infer_summaries[0].first_correct_s, 0.2);
  EXPECT_TRUE(std::isnan(in.infer_summaries[0].convergence_s));
  EXPECT_TRUE(std::isnan(in.infer_summaries[1].accuracy));
  EXPECT_EQ(
      expect_input_error(
          "trace,graph,model,ticks,phase,counted_ticks,accuracy,first_correct_s,convergence_s,"
          "argmax_switches\nt,g,tasc,10,grasp,6,1.5,0,0,1\n")
          .field(),
      "line 2, column 'accuracy'");
}

TEST(ScoreInputs, DuplicateTrialAcrossShardsNamesBothFiles) {
  TempDir dir;
  spit(
      dir / "shard0/trials.csv",
      kTrialsHeader + "mm,tasc,s1,1,keyboard,1,,1,1,1,0,0,\nmm,tasc,s1,2,keyboard,1,,1,1,1,0,0,\n");
  spit(
      dir / "shard1/trials.csv",
      kTrialsHeader + "mm,tasc,s1,3,keyboard,1,,1,1,1,0,0,\nmm,tasc,s1,2,keyboard,1,,2,2,2,0,0,\n");
  // The same seed for another user model or method is a different trial.
  spit(dir / "shard2/trials.csv",
       kTrialsHeader +
           "mm,tasc,s1,2,joystick,1,,1,1,1,0,0,\nmm,teleop,s1,2,keyboard,1,,1,1,1,0,0,\n");
  const auto ok = read_score_inputs(collect_score_files({dir / "shard0", dir / "shard2"}));
  EXPECT_EQ(ok.trials.size(), 4u);
  try {
    read_score_inputs(collect_score_files({dir.path()}));
    FAIL() << "duplicate not detected";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((dir / "shard0/trials.csv").string()), std::string::npos) << what;
    EXPECT_NE(what.find((dir / "shard1/trials.csv").string()), std::string::npos) << what;
    EXPECT_EQ(e.field(), "line 3");
  }
}

TEST(ScoreInputs, FoldersAreSearchedByFileNameAndSorted) {
  TempDir dir;
  spit(dir / "b/trials.csv", kTrialsHeader);
  spit(dir / "a/trials-shard-1.csv", kTrialsHeader);
  spit(dir / "a/traces/trial-0001.csv", "t_s,u_x\n0,0\n");  // a trace: not a score input, skipped
  spit(dir / "a/run.json", "{}");
  const auto files = collect_score_files({dir.path()});
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], dir / "a/trials-shard-1.csv");
  EXPECT_EQ(files[1], dir / "b/trials.csv");
  // Named directly, a file must be recognised.
  EXPECT_THROW(read_score_inputs(collect_score_files({dir / "a/traces/trial-0001.csv"})),
               InputError);
  EXPECT_THROW(collect_score_files({dir / "nothing-here"}), InputError);
  EXPECT_THROW(collect_score_files({dir / "b", dir / "b/trials.csv"}), InputError);  // given twice
}

}  // namespace
}  // namespace tasc
