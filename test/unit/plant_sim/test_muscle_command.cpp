// match_muscle_command: names matched to the plant's muscles; anything incomplete or not a
// length is rejected with a reason and never written.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "ddc/plant_sim/muscle_command.hpp"

namespace ddc::plant_sim {
namespace {

const plant::PerMuscle kUntouched = {-1, -1, -1};

std::optional<std::string> match(const std::vector<std::string>& names, const std::vector<double>& lengths,
                                 plant::PerMuscle& out) {
  return match_muscle_command(names, lengths, out);
}

TEST(MatchMuscleCommand, OrdersLengthsByPlantMuscleWhateverTheMessageOrder) {
  plant::PerMuscle out = kUntouched;
  EXPECT_FALSE(match({"gastrocnemius", "tibialis_anterior", "soleus"}, {0.53, 0.41, 0.33}, out));
  EXPECT_EQ(out, (plant::PerMuscle{0.41, 0.33, 0.53}));
}

TEST(MatchMuscleCommand, RejectsAndDoesNotWriteIncompleteOrBadCommands) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::string> all = {"tibialis_anterior", "soleus", "gastrocnemius"};
  struct Case {
    std::vector<std::string> names;
    std::vector<double> lengths;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {{"tibialis_anterior", "soleus", "peroneus"}, {0.4, 0.3, 0.5}, "unknown muscle 'peroneus'"},
      {{"tibialis_anterior", "soleus"}, {0.4, 0.3}, "missing gastrocnemius"},
      {{"tibialis_anterior", "soleus", "soleus"}, {0.4, 0.3, 0.3}, "muscle 'soleus' given twice"},
      {all, {0.4, 0.3}, "3 names but 2 lengths"},
      {all, {0.4, nan, 0.5}, "soleus: length nan m is not a finite length > 0"},
      {all, {0.4, 0.3, inf}, "gastrocnemius: length inf m is not a finite length > 0"},
      {all, {0.0, 0.3, 0.5}, "tibialis_anterior: length 0 m is not a finite length > 0"},
      {{}, {}, "missing tibialis_anterior"},
  };
  for (const Case& c : cases) {
    plant::PerMuscle out = kUntouched;
    const auto reason = match(c.names, c.lengths, out);
    ASSERT_TRUE(reason.has_value()) << "accepted: " << c.reason;
    EXPECT_EQ(*reason, c.reason);
    EXPECT_EQ(out, kUntouched) << c.reason;
  }
}

}  // namespace
}  // namespace ddc::plant_sim
