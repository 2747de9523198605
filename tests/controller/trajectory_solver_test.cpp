#include "intman/trajectory_solver.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace intman {
namespace {

TEST(MakeSolver, MakesEveryNamedSolverUnderItsName) {
  EXPECT_EQ(TrajectorySolverNames(), (std::vector<std::string>{"ipm", "ipopt"}));
  for (const std::string& name : TrajectorySolverNames()) {
    const auto solver = MakeSolver(name);
    ASSERT_NE(solver, nullptr) << name;
    EXPECT_EQ(solver->name(), name);
  }
}

// It returned nullptr, which a library caller stored and later dereferenced.
TEST(MakeSolver, RefusesAnUnknownNameNamingTheKnownOnes) {
  try {
    MakeSolver("nope");
    ADD_FAILURE() << "made a solver named nope";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown solver 'nope' (known: ipm, ipopt)");
  }
  EXPECT_THROW(MakeSolver(""), std::invalid_argument);
  EXPECT_THROW(MakeSolver("IPM"), std::invalid_argument);
}

}  // namespace
}  // namespace intman
