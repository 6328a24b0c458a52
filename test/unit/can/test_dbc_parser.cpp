#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "ddc/can/dbc.hpp"

namespace ddc::can {
namespace {

const std::string kConstructsPath = std::string(DDC_CAN_TEST_DATA_DIR) + "/constructs.dbc";

class ConstructsDbc : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { db_ = new DbcDatabase(load_dbc(kConstructsPath)); }
  static void TearDownTestSuite() {
    delete db_;
    db_ = nullptr;
  }
  static const Message& message(std::string_view name) {
    const Message* m = db_->find_message(name);
    EXPECT_NE(m, nullptr) << name;
    return *m;
  }
  static const Signal& signal(std::string_view msg, std::string_view sig) {
    const Signal* s = message(msg).find_signal(sig);
    EXPECT_NE(s, nullptr) << msg << "." << sig;
    return *s;
  }
  static DbcDatabase* db_;
};
DbcDatabase* ConstructsDbc::db_ = nullptr;

TEST_F(ConstructsDbc, ReadsVersionNodesAcrossLinesAndValueTables) {
  EXPECT_EQ(db_->version, "constructs 1");
  ASSERT_EQ(db_->nodes.size(), 3U);
  EXPECT_EQ(db_->nodes[2].name, "GATEWAY");  // BU_ continued on the next line
  ASSERT_EQ(db_->value_tables.count("Gears"), 1U);
  EXPECT_EQ(db_->value_tables.at("Gears").at(3), "D");
  EXPECT_TRUE(db_->value_tables.at("Empty").empty());
}

TEST_F(ConstructsDbc, ReadsIntelSignalFields) {
  const Message& m = message("INTEL_ODD");
  EXPECT_EQ(m.id, 100U);
  EXPECT_FALSE(m.extended);
  EXPECT_EQ(m.length, 8U);
  EXPECT_EQ(m.transmitter, "ECU_A");
  const Signal& s = signal("INTEL_ODD", "S12_AT_13");
  EXPECT_EQ(s.start_bit, 13);
  EXPECT_EQ(s.length, 12);
  EXPECT_EQ(s.byte_order, ByteOrder::kLittleEndian);
  EXPECT_TRUE(s.is_signed);
  EXPECT_DOUBLE_EQ(s.factor, 0.5);
  EXPECT_DOUBLE_EQ(s.offset, -1);
  EXPECT_DOUBLE_EQ(s.min, -1025);
  EXPECT_DOUBLE_EQ(s.max, 1022.5);
  EXPECT_EQ(s.unit, "deg");
  EXPECT_EQ(s.receivers, (std::vector<std::string>{"ECU_B", "GATEWAY"}));
  // Space-separated receivers, as some tools write them.
  EXPECT_EQ(signal("INTEL_ODD", "U7_AT_57").receivers, (std::vector<std::string>{"ECU_B", "GATEWAY"}));
}

TEST_F(ConstructsDbc, ReadsMotorolaSignalFields) {
  const Signal& s = signal("MOTOROLA_ODD", "M9_AT_44");
  EXPECT_EQ(s.start_bit, 44);
  EXPECT_EQ(s.length, 9);
  EXPECT_EQ(s.byte_order, ByteOrder::kBigEndian);
  EXPECT_FALSE(s.is_signed);
  EXPECT_DOUBLE_EQ(s.factor, 0.25);
  EXPECT_DOUBLE_EQ(s.offset, 10);
  EXPECT_EQ(s.unit, "km/h");
}

TEST_F(ConstructsDbc, HandlesTheExtendedIdFlag) {
  const Message& m = message("EXT_MUX");
  EXPECT_TRUE(m.extended);
  EXPECT_EQ(m.id, 0x400U);
  EXPECT_EQ(db_->find_message(0x400, true), &m);
  EXPECT_EQ(db_->find_message(0x400, false), nullptr);
}

TEST_F(ConstructsDbc, ReadsMultiplexing) {
  EXPECT_TRUE(signal("EXT_MUX", "MODE").is_multiplexor);
  EXPECT_FALSE(signal("EXT_MUX", "MODE").multiplexer_value.has_value());
  EXPECT_EQ(signal("EXT_MUX", "TEMPERATURE").multiplexer_value, 0U);
  EXPECT_EQ(signal("EXT_MUX", "PRESSURE").multiplexer_value, 1U);
  EXPECT_TRUE(signal("EXT_MUX", "SUBMUX").is_multiplexor);  // m2M
  EXPECT_EQ(signal("EXT_MUX", "SUBMUX").multiplexer_value, 2U);
  EXPECT_FALSE(signal("EXT_MUX", "ALWAYS").multiplexer_value.has_value());
  EXPECT_EQ(message("EXT_MUX").multiplexor()->name, "MODE");
}

TEST_F(ConstructsDbc, ReadsCommentsOfEveryKind) {
  EXPECT_EQ(db_->comment, "Network comment");
  EXPECT_EQ(db_->find_node("ECU_A")->comment, "Engine ECU");
  EXPECT_EQ(message("INTEL_ODD").comment, "Intel layout at odd positions");
  EXPECT_EQ(signal("MOTOROLA_ODD", "M11_AT_2").comment, "A comment\nover two lines with \"quotes\"");
}

TEST_F(ConstructsDbc, ReadsAttributeDefinitionsDefaultsAndValues) {
  const AttributeDefinition* cycle = db_->find_attribute_definition("GenMsgCycleTime");
  ASSERT_NE(cycle, nullptr);
  EXPECT_EQ(cycle->scope, AttributeScope::kMessage);
  EXPECT_EQ(cycle->type, AttributeType::kInt);
  EXPECT_DOUBLE_EQ(cycle->max, 10000);
  EXPECT_EQ(db_->find_attribute_definition("NodeAddress")->type, AttributeType::kHex);
  EXPECT_EQ(db_->find_attribute_definition("SigScale")->type, AttributeType::kFloat);
  EXPECT_DOUBLE_EQ(db_->find_attribute_definition("SigScale")->max, 1500);
  const AttributeDefinition* send = db_->find_attribute_definition("SendType");
  EXPECT_EQ(send->enum_values, (std::vector<std::string>{"Cyclic", "Event", "IfActive"}));

  EXPECT_EQ(db_->attribute(message("INTEL_ODD").attributes, "GenMsgCycleTime"), AttributeValue{std::int64_t{20}});
  // Not set on MOTOROLA_ODD: the BA_DEF_DEF_ default applies.
  EXPECT_EQ(db_->attribute(message("MOTOROLA_ODD").attributes, "GenMsgCycleTime"), AttributeValue{std::int64_t{100}});
  // The send period, the same way: its own value, else the default.
  EXPECT_EQ(db_->cycle_time_ms(message("INTEL_ODD")), 20.0);
  EXPECT_EQ(db_->cycle_time_ms(message("MOTOROLA_ODD")), 100.0);
  DbcDatabase none;
  EXPECT_EQ(none.cycle_time_ms(Message{}), std::nullopt) << "neither a value nor a default";
  EXPECT_EQ(db_->attribute(message("MOTOROLA_ODD").attributes, "SendType"), AttributeValue{std::string("IfActive")});
  EXPECT_EQ(db_->attribute(message("INTEL_ODD").attributes, "SendType"), AttributeValue{std::string("Event")});
  EXPECT_EQ(db_->attribute(db_->find_node("ECU_A")->attributes, "NodeAddress"), AttributeValue{std::int64_t{18}});
  EXPECT_EQ(db_->attribute(signal("INTEL_ODD", "S12_AT_13").attributes, "SigScale"), AttributeValue{0.75});
  EXPECT_EQ(db_->attribute(db_->attributes, "DBName"), AttributeValue{std::string("constructs")});
  EXPECT_EQ(db_->find_attribute_definition("RelAttr"), nullptr);  // BA_DEF_REL_ is skipped
}

TEST_F(ConstructsDbc, ReadsValueDescriptionsAndFloatTypes) {
  const auto& values = signal("EXT_MUX", "MODE").value_descriptions;
  ASSERT_EQ(values.size(), 3U);
  EXPECT_EQ(values.at(1), "PRESSURE");
  EXPECT_EQ(signal("FLOATS", "F32").value_type, ValueType::kFloat32);
  EXPECT_EQ(signal("DOUBLE", "F64").value_type, ValueType::kFloat64);
  EXPECT_EQ(signal("INTEL_ODD", "U5_AT_3").value_type, ValueType::kInteger);
}

TEST_F(ConstructsDbc, DropsTheIndependentSignalMessageAndKeepsSenders) {
  EXPECT_EQ(db_->find_message("VECTOR__INDEPENDENT_SIG_MSG"), nullptr);
  EXPECT_EQ(db_->messages.size(), 5U);
  EXPECT_EQ(message("INTEL_ODD").senders, (std::vector<std::string>{"ECU_A", "GATEWAY"}));
  EXPECT_TRUE(db_->warnings.empty()) << db_->warnings.front().text;
}

TEST(DbcParser, ParsesFromAStream) {
  std::istringstream in("VERSION \"\"\nBU_: A\nBO_ 1 M: 1 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n");
  const DbcDatabase db = parse_dbc(in, "stream.dbc");
  EXPECT_EQ(db.source, "stream.dbc");
  ASSERT_EQ(db.messages.size(), 1U);
  EXPECT_EQ(db.messages[0].signals[0].name, "S");
}

TEST(DbcParser, SkipsUnknownSectionsAndComments) {
  const DbcDatabase db = parse_dbc_string(
      "// a tool's comment line\n"
      "BU_: A\n"
      "FUTURE_SECTION_ 1 2 \"x\" ;\n"
      "BO_ 1 M: 1 A\n"
      " SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n"
      "CAT_DEF_ 1 cat 0;\n",
      "t.dbc");
  EXPECT_EQ(db.messages.size(), 1U);
}

TEST(DbcParser, WarnsAboutReferencesToMissingSignals) {
  const DbcDatabase db = parse_dbc_string(
      "BU_: A\nBO_ 1 M: 1 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n"
      "CM_ SG_ 1 GONE \"removed signal\";\nVAL_ 2 X 0 \"a\" ;\n",
      "t.dbc");
  ASSERT_EQ(db.warnings.size(), 2U);
  EXPECT_EQ(db.warnings[0].text, "t.dbc:4: CM_: message 'M' has no signal 'GONE'; ignored");
  EXPECT_EQ(db.warnings[0].kind, DbcWarningKind::kUnresolvedReference);
  EXPECT_EQ(db.warnings[0].line, 4);
  EXPECT_EQ(db.warnings[1].text, "t.dbc:5: VAL_: no message with id 2; ignored");
}

TEST(DbcParser, ReportsAMissingFile) {
  try {
    load_dbc("/nonexistent/x.dbc");
    FAIL();
  } catch (const DbcError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.dbc: cannot open DBC file");
  }
}

struct MalformedCase {
  const char* name;
  const char* text;
  const char* message;  // exact error text
};

class MalformedDbc : public ::testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedDbc, IsRejectedWithFileAndLineInStrictMode) {
  const MalformedCase& c = GetParam();
  DbcParseOptions strict;
  strict.strict = true;
  try {
    parse_dbc_string(c.text, "bad.dbc", strict);
    FAIL() << "accepted: " << c.text;
  } catch (const DbcError& e) {
    EXPECT_EQ(std::string(e.what()), c.message);
  }
}

TEST_P(MalformedDbc, LoadsWithTheErrorAsAWarningOtherwise) {
  const MalformedCase& c = GetParam();
  const DbcDatabase db = parse_dbc_string(c.text, "bad.dbc");
  ASSERT_FALSE(db.warnings.empty());
  // The strict error, then what was assumed or dropped.
  EXPECT_EQ(db.warnings.front().text.rfind(std::string(c.message) + ";", 0), 0U) << db.warnings.front().text;
}

INSTANTIATE_TEST_SUITE_P(
    Lines, MalformedDbc,
    ::testing::Values(
        MalformedCase{"BadByteOrder", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@2+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: expected byte order 0 (Motorola) or 1 (Intel), got '2'"},
        MalformedCase{"MissingColon", "BU_: A\nBO_ 1 M: 8 A\n SG_ S 0|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: expected ':', got '0'"},
        MalformedCase{"MissingSign", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1 (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: expected '+' (unsigned) or '-' (signed), got '('"},
        MalformedCase{"FactorNotNumber", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (x,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: expected factor, got 'x'"},
        MalformedCase{"ZeroFactor", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (0,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: factor must not be 0"},
        MalformedCase{"ZeroLength", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|0@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: bit length 0 not in 1..64"},
        MalformedCase{"IntelDoesNotFit", "BU_: A\nBO_ 1 M: 2 A\n SG_ S : 9|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: 8 bits from start bit 9 (Intel) do not fit in message 'M' of 2 bytes"},
        MalformedCase{"MotorolaDoesNotFit", "BU_: A\nBO_ 1 M: 2 A\n SG_ S : 10|12@0+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: 12 bits from start bit 10 (Motorola) do not fit in message 'M' of 2 bytes"},
        MalformedCase{"BadMultiplexIndicator", "BU_: A\nBO_ 1 M: 8 A\n SG_ S mx : 0|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: bad multiplexer indicator 'mx' (expected M, mN or mNM)"},
        MalformedCase{"MultiplexedWithoutMultiplexor", "BU_: A\nBO_ 1 M: 8 A\n SG_ S m1 : 0|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:3: SG_ S: multiplexed signal in message 'M' without a multiplexor (M)"},
        MalformedCase{"SignalOutsideMessage", "BU_: A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:2: SG_ outside a BO_ message"},
        MalformedCase{"DuplicateMessageId", "BU_: A\nBO_ 1 M: 8 A\nBO_ 1 N: 8 A\n",
                      "bad.dbc:3: BO_ N: id 1 already used by message 'M'"},
        MalformedCase{"DuplicateSignal",
                      "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n SG_ S : 8|8@1+ (1,0) [0|255] \"\" A\n",
                      "bad.dbc:4: SG_ S: duplicate signal in message 'M'"},
        MalformedCase{"StandardIdTooLarge", "BU_: A\nBO_ 2048 M: 8 A\n",
                      "bad.dbc:2: BO_ M: id 2048 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000)"},
        MalformedCase{"BadLength", "BU_: A\nBO_ 1 M: 9 A\n",
                      "bad.dbc:2: BO_ M: length 9 is not a CAN or CAN FD payload length"},
        MalformedCase{"UnterminatedString", "BU_: A\nCM_ \"runs\nto the end\n",
                      "bad.dbc:2: unterminated string"},
        MalformedCase{"Garbage", "BU_: A\nhello world\n",
                      "bad.dbc:2: unexpected 'hello' at the start of a statement (not a DBC keyword)"},
        MalformedCase{"StrayNumber", "BU_: A\n42\n", "bad.dbc:2: unexpected '42' at the start of a statement"},
        MalformedCase{"BadCharacter", "BU_: A $\n", "bad.dbc:1: unexpected character 0x24 outside a string"},
        MalformedCase{"CommentWithoutSemicolon", "BU_: A\nCM_ BU_ A \"x\"\nBO_ 1 M: 8 A\n",
                      "bad.dbc:3: CM_: expected ';', got 'BO_'"},
        MalformedCase{"UnknownAttributeType", "BA_DEF_ BO_ \"X\" BOOL;\n",
                      "bad.dbc:1: BA_DEF_ \"X\": unknown attribute type 'BOOL' (expected INT, HEX, FLOAT, STRING or ENUM)"},
        MalformedCase{"DefaultWithoutDefinition", "BA_DEF_DEF_ \"X\" 1;\n",
                      "bad.dbc:1: BA_DEF_DEF_ \"X\": attribute has no BA_DEF_"},
        MalformedCase{"EnumLabelUnknown", "BA_DEF_ BO_ \"E\" ENUM \"a\",\"b\";\nBA_DEF_DEF_ \"E\" \"c\";\n",
                      "bad.dbc:2: BA_DEF_DEF_ \"E\": 'c' is not one of the ENUM labels"},
        MalformedCase{"IntAttributeNotInteger", "BA_DEF_ \"I\" INT 0 10;\nBA_ \"I\" 2.5;\n",
                      "bad.dbc:2: BA_ \"I\": value '2.5' is not an integer"},
        MalformedCase{"FloatValtypeWrongLength",
                      "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" A\nSIG_VALTYPE_ 1 S : 1;\n",
                      "bad.dbc:4: SIG_VALTYPE_ S: a float signal must be 32 bits, not 16"},
        MalformedCase{"ValueWithoutLabel", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" A\nVAL_ 1 S 0 ;\n",
                      "bad.dbc:4: VAL_: expected a label string, got ';'"},
        MalformedCase{"MalformedNumber", "BU_: A\nBO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1x,0) [0|0] \"\" A\n",
                      "bad.dbc:3: malformed number '1x...'"}),
    [](const ::testing::TestParamInfo<MalformedCase>& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace ddc::can
