// PolicySpec's text form (docs/design.md §7.5), python:MODULE.FUNCTION among
// it, and the composition root's plug-in point AddBuiltinPolicy.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "intman/policy_registry.hpp"

namespace intman {
namespace {

TEST(PolicySpec, PythonsPathIsItsFirstItemAndComesBackFirst) {
  const PolicySpec a = PolicySpec::Parse("python:a.b.c");
  EXPECT_EQ(a.name, "python");
  EXPECT_EQ(a.parameters, (std::map<std::string, std::string>{{"callable", "a.b.c"}}));
  EXPECT_EQ(a.ToString(), "python:a.b.c");
  const PolicySpec b = PolicySpec::Parse("python:pkg.mod.Policy,timeout_s=2.5");
  EXPECT_EQ(b.parameters.at("callable"), "pkg.mod.Policy");
  EXPECT_EQ(b.parameters.at("timeout_s"), "2.5");
  // "callable" sorts before "timeout_s" but after "a": the path is still first.
  EXPECT_EQ(b.ToString(), "python:pkg.mod.Policy,timeout_s=2.5");
  EXPECT_EQ(PolicySpec::Parse("python:m.f,a=1").ToString(), "python:m.f,a=1");
  EXPECT_EQ(PolicySpec::Parse("python:callable=m.f").ToString(), "python:m.f");
  EXPECT_EQ(PolicySpec::Parse("python").parameters.size(), 0u);
  for (const std::string text : {"python:a.b.c", "python:x.y,timeout_s=1", "python"})
    EXPECT_EQ(PolicySpec::Parse(PolicySpec::Parse(text).ToString()).ToString(), text);
}

TEST(PolicySpec, PythonsMalformedSpecsAreRefused) {
  auto message = [](const std::string& text) {
    try {
      PolicySpec::Parse(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("parsed");
  };
  EXPECT_EQ(message("python:"), "policy 'python': expected python:MODULE.FUNCTION, got 'python:'");
  EXPECT_EQ(message("python:,timeout_s=1"),
            "policy 'python': expected python:MODULE.FUNCTION, got 'python:,timeout_s=1'");
  EXPECT_EQ(message("python:a.b,c.d"), "policy 'python': expected key=value, got 'c.d'");
  EXPECT_EQ(message("python:a.b,callable=c.d"),
            "policy 'python': parameter 'callable' given twice");
}

TEST(PolicySpec, OtherPoliciesKeepTheirRules) {
  EXPECT_THROW(PolicySpec::Parse("ttr:a.b"), std::invalid_argument);
  EXPECT_THROW(PolicySpec::Parse("bestseq:max_orders"), std::invalid_argument);
  EXPECT_THROW(PolicySpec::Parse(":x=1"), std::invalid_argument);
  const PolicySpec s = PolicySpec::Parse("bestseq:max_orders=3,max_seconds=2");
  EXPECT_EQ(s.ToString(), "bestseq:max_orders=3,max_seconds=2");
  // A parameter called "callable" of another policy is an ordinary one.
  EXPECT_EQ(PolicySpec::Parse("cml:callable=x").ToString(), "cml:callable=x");
}

TEST(PolicyRegistry, AddedEntriesComeAfterTheBuiltInOnes) {
  const size_t before = BuiltinPolicies().entries().size();
  PolicyEntry e;
  e.name = "test-added";
  e.description = "added by the test";
  e.make = [](const PolicySpec&, const PolicyContext& context) {
    return BuiltinPolicies().Make(PolicySpec::Parse("ttr"), context);
  };
  AddBuiltinPolicy(e);
  AddBuiltinPolicy(e);  // the same name again replaces it
  const PolicyRegistry r = BuiltinPolicies();
  ASSERT_EQ(r.entries().size(), before + 1);
  EXPECT_EQ(r.entries().back().name, "test-added");
  EXPECT_EQ(r.Make(PolicySpec::Parse("test-added"), {})->name(), "ttr");
}

}  // namespace
}  // namespace intman
