// Typed parameters: declaration, overrides, validation messages, atomic sets, callbacks, events.

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "ddc/core/parameters.hpp"

namespace ddc::core {
namespace {

constexpr std::string_view kNode = "controller";

ParameterDescriptor integer(std::string name, std::int64_t from, std::int64_t to, std::int64_t step = 0) {
  ParameterDescriptor d;
  d.name = std::move(name);
  d.type = ParameterType::Integer;
  d.integer_range = IntegerRange{from, to, step};
  return d;
}

ParameterDescriptor floating(std::string name, double from, double to, double step = 0) {
  ParameterDescriptor d;
  d.name = std::move(name);
  d.type = ParameterType::Double;
  d.floating_point_range = FloatingPointRange{from, to, step};
  return d;
}

ParameterDescriptor typed(std::string name, ParameterType type) {
  ParameterDescriptor d;
  d.name = std::move(name);
  d.type = type;
  return d;
}

/// A store that records every event it emits.
struct Recorded {
  Recorded() {
    store.on_event([this](const ParameterEvent& e) { events.push_back(e); });
  }
  ParameterStore store{std::string(kNode)};
  std::vector<ParameterEvent> events;
};

std::vector<std::string> names(const std::vector<Parameter>& parameters) {
  std::vector<std::string> out;
  for (const auto& p : parameters) out.push_back(p.name);
  return out;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "(no ParameterError)";
}

// --- values -----------------------------------------------------------------------------

TEST(ParameterValue, TypeOfAndTypeNameFollowRclInterfaces) {
  EXPECT_EQ(type_of(ParameterValue{}), ParameterType::NotSet);
  EXPECT_EQ(type_of(true), ParameterType::Bool);
  EXPECT_EQ(type_of(std::int64_t{3}), ParameterType::Integer);
  EXPECT_EQ(type_of(0.5), ParameterType::Double);
  EXPECT_EQ(type_of(std::string("a")), ParameterType::String);
  EXPECT_EQ(type_of(std::vector<bool>{true}), ParameterType::BoolArray);
  EXPECT_EQ(type_of(std::vector<std::int64_t>{1}), ParameterType::IntegerArray);
  EXPECT_EQ(type_of(std::vector<double>{1}), ParameterType::DoubleArray);
  EXPECT_EQ(type_of(std::vector<std::string>{"a"}), ParameterType::StringArray);
  EXPECT_EQ(static_cast<int>(ParameterType::StringArray), 9);
  EXPECT_EQ(type_name(ParameterType::IntegerArray), "integer array");
  EXPECT_EQ(type_name(ParameterType::Double), "double");
}

TEST(ParameterValue, LiteralsSelectTheNaturalAlternative) {
  EXPECT_EQ(type_of(ParameterValue("abc")), ParameterType::String);
  EXPECT_EQ(type_of(ParameterValue(3)), ParameterType::Integer);
  EXPECT_EQ(type_of(ParameterValue(2.5F)), ParameterType::Double);
}

TEST(ParameterValue, ToStringWritesYamlLikeText) {
  EXPECT_EQ(to_string(true), "true");
  EXPECT_EQ(to_string(std::int64_t{-3}), "-3");
  EXPECT_EQ(to_string(0.5), "0.5");
  EXPECT_EQ(to_string(1.0), "1.0");  // stays a double when read back
  EXPECT_EQ(to_string(0.1), "0.1");  // shortest round-trip form
  EXPECT_EQ(to_string(1e300), "1e+300");
  EXPECT_EQ(to_string(std::numeric_limits<double>::infinity()), ".inf");
  EXPECT_EQ(to_string(std::string("abc")), "abc");
  EXPECT_EQ(to_string(std::vector<std::int64_t>{1, 2}), "[1, 2]");
  EXPECT_EQ(to_string(std::vector<double>{1, 2.5}), "[1.0, 2.5]");
  EXPECT_EQ(to_string(std::vector<bool>{true, false}), "[true, false]");
  EXPECT_EQ(to_string(std::vector<std::string>{"a", "b c"}), "[\"a\", \"b c\"]");
  EXPECT_EQ(to_string(std::vector<std::string>{}), "[]");
  EXPECT_EQ(to_string(ParameterValue{}), "not set");
}

// --- declaration ------------------------------------------------------------------------

TEST(ParameterStore, DeclareReturnsTheDefaultWhenNothingOverridesIt) {
  ParameterStore store("n");
  EXPECT_EQ(store.declare(floating("kp", 0, 10), 0.5), ParameterValue(0.5));
  EXPECT_TRUE(store.has("kp"));
  EXPECT_EQ(store.get_as<double>("kp"), 0.5);
}

TEST(ParameterStore, DeclareTakesTheTypeFromTheDefaultWhenTheDescriptorHasNone) {
  ParameterStore store("n");
  ParameterDescriptor d;
  d.name = "mode";
  store.declare(d, std::string("pid1"));
  EXPECT_EQ(store.describe({"mode"}).at(0).type, ParameterType::String);
  EXPECT_EQ(store.set({{"mode", std::int64_t{1}}}).reason, "mode: expected string, got integer 1");
}

TEST(ParameterStore, DeclareRejectsADuplicateName) {
  ParameterStore store("n");
  store.declare(typed("a", ParameterType::Bool), true);
  EXPECT_EQ(error_of([&] { store.declare(typed("a", ParameterType::Bool), false); }), "a: already declared");
  EXPECT_EQ(store.get_as<bool>("a"), true);
}

TEST(ParameterStore, DeclareRejectsAnInconsistentDescriptor) {
  ParameterStore store("n");
  ParameterDescriptor wrong_range = floating("x", 0, 1);
  wrong_range.type = ParameterType::Integer;
  EXPECT_EQ(error_of([&] { store.declare(wrong_range, std::int64_t{0}); }),
            "x: a floating-point range needs a double type, not integer");
  EXPECT_EQ(error_of([&] { store.declare(integer("y", 5, 1), std::int64_t{3}); }),
            "y: invalid integer range [5, 1]");
  EXPECT_EQ(error_of([&] { store.declare(integer("z", 0, 10, -1), std::int64_t{3}); }),
            "z: invalid integer range [0, 10] in steps of -1");
  EXPECT_EQ(error_of([&] { store.declare(typed("w", ParameterType::NotSet), ParameterValue{}); }),
            "w: needs a type or a default value");
  EXPECT_EQ(error_of([&] { store.declare(typed("", ParameterType::Bool), true); }),
            "parameter name is empty");
  EXPECT_FALSE(store.has("x"));
  EXPECT_FALSE(store.has("y"));
}

TEST(ParameterStore, DeclareRejectsADefaultThatBreaksItsOwnRange) {
  ParameterStore store("n");
  EXPECT_EQ(error_of([&] { store.declare(integer("alpha", 0, 1000), std::int64_t{-3}); }),
            "alpha = -3: must be in [0, 1000] (default value)");
  EXPECT_FALSE(store.has("alpha"));
}

TEST(ParameterStore, DeclareUsesTheLastMatchingOverride) {
  ParameterStore store("n");
  store.set_overrides(
      {{{"kp", 1.5}, "config/c.yaml:3"}, {{"ki", 0.1}, "config/c.yaml:4"}, {{"kp", 2.5}, "--param"}});
  EXPECT_EQ(store.declare(floating("kp", 0, 10), 0.5), ParameterValue(2.5));
  EXPECT_EQ(store.get_as<double>("kp"), 2.5);
}

TEST(ParameterStore, OverrideOutOfRangeIsRejectedAtDeclareNamingItsSource) {
  ParameterStore store("n");
  store.set_overrides({{{"controller.alpha", std::int64_t{-3}}, "config/controller.yaml:7"}});
  EXPECT_EQ(error_of([&] { store.declare(integer("controller.alpha", 0, 1000), std::int64_t{30}); }),
            "controller.alpha = -3: must be in [0, 1000] (config/controller.yaml:7)");
  EXPECT_FALSE(store.has("controller.alpha"));
}

TEST(ParameterStore, OverrideOfTheWrongTypeIsRejectedAtDeclareNamingItsSource) {
  ParameterStore store("n");
  store.set_overrides({{{"kp", std::string("abc")}, "--param"}});
  EXPECT_EQ(error_of([&] { store.declare(floating("kp", 0, 10), 0.5); }),
            "kp: expected double, got string \"abc\" (--param)");
}

TEST(ParameterStore, UnusedOverridesAreReported) {
  ParameterStore store("n");
  store.set_overrides({{{"kp", 1.0}, "a.yaml:2"}, {{"kpp", 1.0}, "a.yaml:3"}, {{"kp", 2.0}, "--param"}});
  store.declare(floating("kp", 0, 10), 0.5);
  const auto unused = store.unused_overrides();
  ASSERT_EQ(unused.size(), 1U);
  EXPECT_EQ(unused[0].parameter.name, "kpp");
  EXPECT_EQ(unused[0].source, "a.yaml:3");
}

TEST(ParameterStore, DeclarationEmitsAnEventWithTheNewParameter) {
  Recorded r;
  r.store.set_overrides({{{"rate_hz", std::int64_t{50}}, "--param"}});
  r.store.declare(integer("rate_hz", 1, 1000), std::int64_t{5});
  ASSERT_EQ(r.events.size(), 1U);
  EXPECT_EQ(r.events[0].node, kNode);
  ASSERT_EQ(r.events[0].new_parameters.size(), 1U);
  EXPECT_EQ(r.events[0].new_parameters[0].name, "rate_hz");
  EXPECT_EQ(r.events[0].new_parameters[0].value, ParameterValue(std::int64_t{50}));
  EXPECT_TRUE(r.events[0].changed_parameters.empty());
}

// --- reading ----------------------------------------------------------------------------

TEST(ParameterStore, UnknownNameIsAnErrorNamingIt) {
  ParameterStore store("n");
  EXPECT_FALSE(store.has("foo"));
  EXPECT_EQ(error_of([&] { store.get("foo"); }), "foo: no such parameter");
  EXPECT_EQ(error_of([&] { store.describe({"foo"}); }), "foo: no such parameter");
  EXPECT_EQ(store.set({{"foo", true}}).reason, "foo: no such parameter");
}

TEST(ParameterStore, GetAsChecksTheTypeButReadsIntegersAsDoubles) {
  ParameterStore store("n");
  store.declare(typed("count", ParameterType::Integer), std::int64_t{4});
  store.declare(typed("ids", ParameterType::IntegerArray), std::vector<std::int64_t>{1, 2});
  EXPECT_EQ(store.get_as<std::int64_t>("count"), 4);
  EXPECT_EQ(store.get_as<double>("count"), 4.0);
  EXPECT_EQ(store.get_as<std::vector<double>>("ids"), (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(error_of([&] { store.get_as<std::string>("count"); }), "count: expected string, got integer 4");
  EXPECT_EQ(error_of([&] { store.get_as<bool>("count"); }), "count: expected bool, got integer 4");
}

TEST(ParameterStore, ListMatchesWholeDottedPrefixes) {
  ParameterStore store("n");
  for (const char* name : {"pid.kp", "pid.ki", "pidx", "pid", "rate_hz"}) {
    store.declare(typed(name, ParameterType::Double), 0.0);
  }
  EXPECT_EQ(store.list("pid"), (std::vector<std::string>{"pid", "pid.ki", "pid.kp"}));
  EXPECT_EQ(store.list(), (std::vector<std::string>{"pid", "pid.ki", "pid.kp", "pidx", "rate_hz"}));
  EXPECT_EQ(store.list("pid."), (std::vector<std::string>{"pid", "pid.ki", "pid.kp"}));
  EXPECT_TRUE(store.list("pi").empty());
}

TEST(ParameterStore, DescribeReturnsTheDeclaredDescriptors) {
  ParameterStore store("n");
  ParameterDescriptor d = integer("rate_hz", 1, 100, 1);
  d.description = "control rate [Hz]";
  d.read_only = true;
  store.declare(d, std::int64_t{5});
  const auto described = store.describe({"rate_hz"});
  ASSERT_EQ(described.size(), 1U);
  EXPECT_EQ(described[0].description, "control rate [Hz]");
  EXPECT_TRUE(described[0].read_only);
  ASSERT_TRUE(described[0].integer_range.has_value());
  EXPECT_EQ(described[0].integer_range->to, 100);
}

// --- validation of sets -----------------------------------------------------------------

TEST(ParameterStore, TypeMismatchIsRejectedNamingTheParameterAndTheValue) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  store.declare(typed("count", ParameterType::Integer), std::int64_t{1});
  store.declare(typed("enabled", ParameterType::Bool), false);
  EXPECT_EQ(store.set({{"kp", std::string("abc")}}).reason, "kp: expected double, got string \"abc\"");
  EXPECT_EQ(store.set({{"count", 2.5}}).reason, "count: expected integer, got double 2.5");
  EXPECT_EQ(store.set({{"count", true}}).reason, "count: expected integer, got bool true");
  EXPECT_EQ(store.set({{"enabled", std::int64_t{1}}}).reason, "enabled: expected bool, got integer 1");
  EXPECT_EQ(store.set({{"kp", ParameterValue{}}}).reason, "kp: a declared parameter cannot be unset");
  EXPECT_EQ(store.get_as<double>("kp"), 0.5);
  EXPECT_EQ(store.get_as<std::int64_t>("count"), 1);
}

TEST(ParameterStore, IntegerSetsADoubleParameterAndIsStoredAsDouble) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  EXPECT_TRUE(store.set({{"kp", std::int64_t{3}}}).successful);
  EXPECT_EQ(store.get("kp"), ParameterValue(3.0));
}

TEST(ParameterStore, ReadOnlyParameterIsRejectedBySetButTakesItsOverride) {
  ParameterStore store("n");
  store.set_overrides({{{"rate_hz", std::int64_t{50}}, "config/c.yaml:2"}});
  ParameterDescriptor d = integer("rate_hz", 1, 1000);
  d.read_only = true;
  EXPECT_EQ(store.declare(d, std::int64_t{5}), ParameterValue(std::int64_t{50}));
  const SetResult result = store.set({{"rate_hz", std::int64_t{10}}});
  EXPECT_FALSE(result.successful);
  EXPECT_EQ(result.reason, "rate_hz: read-only");
  EXPECT_EQ(store.get_as<std::int64_t>("rate_hz"), 50);
}

TEST(ParameterStore, IntegerRangeHonoursStepLikeRos2) {
  ParameterStore store("n");
  store.declare(integer("n", 0, 12, 5), std::int64_t{0});
  for (const std::int64_t ok : {0, 5, 10, 12}) {
    EXPECT_TRUE(store.set({{"n", ok}}).successful) << ok;
    EXPECT_EQ(store.get_as<std::int64_t>("n"), ok);
  }
  EXPECT_EQ(store.set({{"n", std::int64_t{7}}}).reason, "n = 7: must be in [0, 12] in steps of 5");
  EXPECT_EQ(store.set({{"n", std::int64_t{15}}}).reason, "n = 15: must be in [0, 12] in steps of 5");
  EXPECT_EQ(store.set({{"n", std::int64_t{-5}}}).reason, "n = -5: must be in [0, 12] in steps of 5");
  EXPECT_EQ(store.get_as<std::int64_t>("n"), 12);
}

TEST(ParameterStore, FloatingPointRangeHonoursStepWithTolerance) {
  ParameterStore store("n");
  store.declare(floating("gain", 0.0, 1.0, 0.1), 0.0);
  for (const double ok : {0.0, 0.3, 0.7, 1.0, 0.1 + 0.2}) {
    EXPECT_TRUE(store.set({{"gain", ok}}).successful) << ok;
  }
  EXPECT_EQ(store.set({{"gain", 0.25}}).reason, "gain = 0.25: must be in [0.0, 1.0] in steps of 0.1");
  EXPECT_EQ(store.set({{"gain", 1.5}}).reason, "gain = 1.5: must be in [0.0, 1.0] in steps of 0.1");
  EXPECT_EQ(store.set({{"gain", std::numeric_limits<double>::quiet_NaN()}}).reason,
            "gain = .nan: must be in [0.0, 1.0] in steps of 0.1");
}

TEST(ParameterStore, FloatingPointRangeWithoutStepAcceptsAnyValueInside) {
  ParameterStore store("n");
  store.declare(floating("alpha", 0, 1000), 30.0);
  EXPECT_TRUE(store.set({{"alpha", 999.999}}).successful);
  EXPECT_EQ(store.set({{"alpha", -3.0}}).reason, "alpha = -3.0: must be in [0.0, 1000.0]");
}

TEST(ParameterStore, RangesApplyToEveryArrayElement) {
  ParameterStore store("n");
  ParameterDescriptor gains = floating("gains", 0, 10);
  gains.type = ParameterType::DoubleArray;
  store.declare(gains, std::vector<double>{1, 2, 3});
  ParameterDescriptor ids = integer("ids", 0, 9);
  ids.type = ParameterType::IntegerArray;
  store.declare(ids, std::vector<std::int64_t>{1});
  EXPECT_EQ(store.set({{"gains", std::vector<double>{1, -1, 3}}}).reason,
            "gains[1] = -1.0: must be in [0.0, 10.0]");
  EXPECT_EQ(store.set({{"ids", std::vector<std::int64_t>{1, 2, 30}}}).reason,
            "ids[2] = 30: must be in [0, 9]");
  EXPECT_EQ(store.get_as<std::vector<double>>("gains"), (std::vector<double>{1, 2, 3}));
}

TEST(ParameterStore, ArraysOfEveryKindCanBeDeclaredAndSet) {
  ParameterStore store("n");
  const std::vector<std::pair<std::string, ParameterValue>> kInitial = {
      {"flags", std::vector<bool>{true, false}},
      {"ids", std::vector<std::int64_t>{1, 2, 3}},
      {"gains", std::vector<double>{0.5, 1.5}},
      {"muscles", std::vector<std::string>{"soleus", "gastrocnemius"}}};
  const std::vector<std::pair<std::string, ParameterValue>> kUpdated = {
      {"flags", std::vector<bool>{false}},
      {"ids", std::vector<std::int64_t>{-7}},
      {"gains", std::vector<double>{2.5, 3.5, 4.5}},
      {"muscles", std::vector<std::string>{"tibialis_anterior"}}};
  for (const auto& [name, value] : kInitial) {
    ParameterDescriptor d;
    d.name = name;
    EXPECT_EQ(store.declare(d, value), value) << name;
  }
  for (const auto& [name, value] : kUpdated) {
    EXPECT_TRUE(store.set({{name, value}}).successful) << name;
    EXPECT_EQ(store.get(name), value) << name;
  }
  EXPECT_EQ(store.get_as<std::vector<std::string>>("muscles"), std::vector<std::string>{"tibialis_anterior"});
  EXPECT_EQ(store.get_as<std::vector<bool>>("flags"), std::vector<bool>{false});
}

TEST(ParameterStore, ArrayKindsDoNotConvertExceptIntegerToDouble) {
  ParameterStore store("n");
  store.declare(typed("ids", ParameterType::IntegerArray), std::vector<std::int64_t>{1});
  store.declare(typed("gains", ParameterType::DoubleArray), std::vector<double>{0.5});
  EXPECT_EQ(store.set({{"ids", std::vector<double>{0.5}}}).reason,
            "ids: expected integer array, got double array [0.5]");
  EXPECT_EQ(store.set({{"gains", std::vector<std::string>{"a"}}}).reason,
            "gains: expected double array, got string array [\"a\"]");
  EXPECT_EQ(store.set({{"gains", std::int64_t{1}}}).reason, "gains: expected double array, got integer 1");
  EXPECT_TRUE(store.set({{"gains", std::vector<std::int64_t>{1, 2}}}).successful);
  EXPECT_EQ(store.get("gains"), ParameterValue(std::vector<double>{1.0, 2.0}));
}

TEST(ParameterStore, AnEmptyArrayFitsAnyArrayType) {
  ParameterStore store("n");
  store.declare(typed("ids", ParameterType::IntegerArray), std::vector<std::int64_t>{1});
  EXPECT_TRUE(store.set({{"ids", std::vector<std::string>{}}}).successful);
  EXPECT_EQ(store.get("ids"), ParameterValue(std::vector<std::int64_t>{}));
}

// --- atomicity, callbacks and events ----------------------------------------------------

TEST(ParameterStore, AtomicSetWithOneBadValueChangesNothingAndEmitsNoEvent) {
  Recorded r;
  r.store.declare(floating("kp", 0, 10), 0.5);
  r.store.declare(floating("ki", 0, 10), 0.1);
  r.events.clear();
  const SetResult result = r.store.set({{"kp", 2.0}, {"ki", 20.0}});
  EXPECT_FALSE(result.successful);
  EXPECT_EQ(result.reason, "ki = 20.0: must be in [0.0, 10.0]");
  EXPECT_EQ(r.store.get_as<double>("kp"), 0.5);
  EXPECT_EQ(r.store.get_as<double>("ki"), 0.1);
  EXPECT_TRUE(r.events.empty());
}

TEST(ParameterStore, SuccessfulSetEmitsOneEventListingTheChangedParameters) {
  Recorded r;
  r.store.declare(floating("kp", 0, 10), 0.5);
  r.store.declare(floating("ki", 0, 10), 0.1);
  r.store.declare(floating("kd", 0, 10), 0.0);
  r.events.clear();
  ASSERT_TRUE(r.store.set({{"kp", 2.0}, {"kd", std::int64_t{1}}}).successful);
  ASSERT_EQ(r.events.size(), 1U);
  EXPECT_EQ(names(r.events[0].changed_parameters), (std::vector<std::string>{"kp", "kd"}));
  EXPECT_EQ(r.events[0].changed_parameters[1].value, ParameterValue(1.0));
  EXPECT_TRUE(r.events[0].new_parameters.empty());
  EXPECT_TRUE(r.events[0].deleted_parameters.empty());
}

TEST(ParameterStore, CallbackRejectionKeepsEverythingAndReturnsItsReason) {
  Recorded r;
  r.store.declare(floating("kp", 0, 10), 0.5);
  r.store.declare(floating("ki", 0, 10), 0.1);
  r.events.clear();
  std::vector<Parameter> seen;
  const CallbackHandle handle = r.store.add_on_set_callback([&](const std::vector<Parameter>& parameters) {
    seen = parameters;
    for (const auto& p : parameters) {
      if (p.name == "ki" && std::get<double>(p.value) > 1.0)
        return SetResult{false, "ki > 1 makes the loop unstable"};
    }
    return SetResult{true, {}};
  });
  const SetResult result = r.store.set({{"kp", std::int64_t{2}}, {"ki", 5.0}});
  EXPECT_FALSE(result.successful);
  EXPECT_EQ(result.reason, "ki > 1 makes the loop unstable");
  EXPECT_EQ(r.store.get_as<double>("kp"), 0.5);
  EXPECT_TRUE(r.events.empty());
  // The callback saw the values as they would be stored (the integer already a double).
  ASSERT_EQ(seen.size(), 2U);
  EXPECT_EQ(seen[0].value, ParameterValue(2.0));
  EXPECT_TRUE(r.store.set({{"ki", 0.5}}).successful);
  EXPECT_EQ(r.store.get_as<double>("ki"), 0.5);
}

TEST(ParameterStore, CallbackRejectionAtDeclareNamesTheValuesSource) {
  ParameterStore store("n");
  const CallbackHandle handle = store.add_on_set_callback([](const std::vector<Parameter>& parameters) {
    return parameters.at(0).name == "mode" && std::get<std::string>(parameters.at(0).value) == "ddc"
               ? SetResult{false, "mode: ddc needs a model"}
               : SetResult{true, {}};
  });
  store.set_overrides({{{"mode", std::string("ddc")}, "config/controller.yaml:3"}});
  EXPECT_EQ(error_of([&] { store.declare(typed("mode", ParameterType::String), std::string("pid1")); }),
            "mode: ddc needs a model (config/controller.yaml:3)");
  EXPECT_FALSE(store.has("mode"));
  EXPECT_NO_THROW(store.declare(typed("rate_hz", ParameterType::Integer), std::int64_t{5}));
}

TEST(ParameterStore, CallbackIsNotAskedWhenValidationAlreadyFailed) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  int calls = 0;
  const CallbackHandle handle = store.add_on_set_callback([&](const std::vector<Parameter>&) {
    ++calls;
    return SetResult{true, {}};
  });
  EXPECT_FALSE(store.set({{"kp", 50.0}}).successful);
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(store.set({{"kp", 5.0}}).successful);
  EXPECT_EQ(calls, 1);
}

TEST(ParameterStore, ThrowingCallbackRejectsWithTheExceptionText) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  const CallbackHandle handle = store.add_on_set_callback(
      [](const std::vector<Parameter>&) -> SetResult { throw std::runtime_error("kp: controller busy"); });
  EXPECT_EQ(store.set({{"kp", 1.0}}).reason, "kp: controller busy");
  EXPECT_EQ(store.get_as<double>("kp"), 0.5);
}

TEST(ParameterStore, CallbackWithoutReasonStillExplainsTheRejection) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  const CallbackHandle handle =
      store.add_on_set_callback([](const std::vector<Parameter>&) { return SetResult{}; });
  EXPECT_EQ(store.set({{"kp", 1.0}}).reason, "rejected by a parameter callback");
}

TEST(ParameterStore, ResetHandleUnregistersTheCallback) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  CallbackHandle handle = store.add_on_set_callback([](const std::vector<Parameter>&) {
    return SetResult{false, "frozen"};
  });
  EXPECT_FALSE(store.set({{"kp", 1.0}}).successful);
  CallbackHandle moved = std::move(handle);
  EXPECT_FALSE(store.set({{"kp", 1.0}}).successful);
  moved.reset();
  EXPECT_TRUE(store.set({{"kp", 1.0}}).successful);
}

TEST(ParameterStore, HandleMayOutliveTheStore) {
  CallbackHandle handle;
  {
    auto store = std::make_unique<ParameterStore>("n");
    handle = store->add_on_set_callback([](const std::vector<Parameter>&) { return SetResult{true, {}}; });
  }
  handle.reset();  // must not touch the destroyed store
  SUCCEED();
}

TEST(ParameterStore, SetIndividuallyAppliesEachEntryOnItsOwn) {
  Recorded r;
  r.store.declare(floating("kp", 0, 10), 0.5);
  r.store.declare(floating("ki", 0, 10), 0.1);
  r.events.clear();
  const auto results = r.store.set_individually({{"kp", 2.0}, {"nope", 1.0}, {"ki", 0.2}});
  ASSERT_EQ(results.size(), 3U);
  EXPECT_TRUE(results[0].successful);
  EXPECT_EQ(results[1].reason, "nope: no such parameter");
  EXPECT_TRUE(results[2].successful);
  EXPECT_EQ(r.store.get_as<double>("kp"), 2.0);
  EXPECT_EQ(r.store.get_as<double>("ki"), 0.2);
  EXPECT_EQ(r.events.size(), 2U);
}

TEST(ParameterStore, SetFromInsideACallbackIsRejectedNotDeadlocked) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  store.declare(floating("ki", 0, 10), 0.1);
  SetResult inner;
  double read_inside = 0;
  const CallbackHandle handle = store.add_on_set_callback([&](const std::vector<Parameter>&) {
    read_inside = store.get_as<double>("kp");  // reads are fine
    inner = store.set({{"ki", 0.2}});
    return SetResult{true, {}};
  });
  EXPECT_TRUE(store.set({{"kp", 1.0}}).successful);
  EXPECT_EQ(read_inside, 0.5);
  EXPECT_FALSE(inner.successful);
  EXPECT_EQ(inner.reason,
            "parameters cannot be set or declared from within a parameter callback or event listener");
  EXPECT_EQ(store.get_as<double>("ki"), 0.1);
}

TEST(ParameterStore, SetFromInsideAnEventListenerIsRejected) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  store.declare(floating("ki", 0, 10), 0.1);
  SetResult inner{true, {}};
  store.on_event([&](const ParameterEvent& e) {
    if (!e.changed_parameters.empty()) inner = store.set({{"ki", 0.2}});
  });
  EXPECT_TRUE(store.set({{"kp", 1.0}}).successful);
  EXPECT_FALSE(inner.successful);
  EXPECT_EQ(store.get_as<double>("ki"), 0.1);
}

TEST(ParameterStore, OverridesCannotBeReplacedFromInsideACallback) {
  ParameterStore store("n");
  store.declare(floating("kp", 0, 10), 0.5);
  std::string inner;
  const CallbackHandle handle = store.add_on_set_callback([&](const std::vector<Parameter>&) {
    try {
      store.set_overrides({});
    } catch (const ParameterError& e) {
      inner = e.what();
    }
    return SetResult{true, {}};
  });
  EXPECT_TRUE(store.set({{"kp", 1.0}}).successful);
  EXPECT_EQ(inner, "parameters cannot be set or declared from within a parameter callback or event listener");
}

TEST(ParameterStore, SetsFromTwoThreadsAreSerialisedAndEachReportedOnce) {
  // Each writer sets a and b together; a reader runs alongside (for the thread sanitizer).
  constexpr int kRounds = 500;
  ParameterStore store("n");
  store.declare(typed("a", ParameterType::Integer), std::int64_t{0});
  store.declare(typed("b", ParameterType::Integer), std::int64_t{0});
  std::int64_t changes_reported = 0;
  store.on_event([&](const ParameterEvent& e) {
    changes_reported += static_cast<std::int64_t>(e.changed_parameters.size());
  });
  const auto writer = [&](std::int64_t sign) {
    for (std::int64_t i = 1; i <= kRounds; ++i)
      ASSERT_TRUE(store.set({{"a", sign * i}, {"b", sign * i}}).successful);
  };
  std::thread first(writer, 1);
  std::thread second(writer, -1);
  for (int i = 0; i < kRounds; ++i) {
    const auto a = store.get_as<std::int64_t>("a");
    EXPECT_LE(std::abs(a), kRounds);
  }
  first.join();
  second.join();
  EXPECT_EQ(changes_reported, 4 * kRounds);
  // The very last set was some writer's final one, and it wrote a and b together.
  EXPECT_EQ(std::abs(store.get_as<std::int64_t>("a")), kRounds);
  EXPECT_EQ(store.get_as<std::int64_t>("a"), store.get_as<std::int64_t>("b"));
}

TEST(ParameterStore, EmptySetSucceedsWithoutAnEvent) {
  Recorded r;
  EXPECT_TRUE(r.store.set({}).successful);
  EXPECT_TRUE(r.events.empty());
}

}  // namespace
}  // namespace ddc::core
