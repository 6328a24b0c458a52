// Each class of quirk real databases have (DbcWarningKind), one small file each in data/:
// non-strict, the expected warning and the messages and signals that survive; strict, the
// error the quirk is.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ddc/can/dbc_codec.hpp"

namespace ddc::can {
namespace {

std::string data_path(const std::string& file) { return std::string(DDC_CAN_TEST_DATA_DIR) + "/" + file; }

DbcDatabase load_quirks(const std::string& file) { return load_dbc(data_path(file)); }

// "file.dbc:7: what" with the test data directory in front of the file name.
std::string at(const std::string& file, int line, const std::string& what) {
  return data_path(file) + ":" + std::to_string(line) + ": " + what;
}

std::vector<std::string> message_names(const DbcDatabase& db) {
  std::vector<std::string> names;
  for (const Message& m : db.messages) names.push_back(m.name);
  return names;
}

std::vector<std::string> signal_names(const Message& m) {
  std::vector<std::string> names;
  for (const Signal& s : m.signals) names.push_back(s.name);
  return names;
}

std::vector<DbcWarningKind> kinds(const DbcDatabase& db) {
  std::vector<DbcWarningKind> k;
  for (const DbcWarning& w : db.warnings) k.push_back(w.kind);
  return k;
}

// The DbcError text that strict parsing of `file` throws, or "" if it does not throw.
std::string strict_error(const std::string& file) {
  DbcParseOptions strict;
  strict.strict = true;
  try {
    load_dbc(data_path(file), strict);
  } catch (const DbcError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kExtendedId = "quirk_extended_id.dbc";
constexpr const char* kDigitName = "quirk_digit_name.dbc";
constexpr const char* kSignalFit = "quirk_signal_fit.dbc";
constexpr const char* kMissingSemicolon = "quirk_missing_semicolon.dbc";
constexpr const char* kInvalidMessage = "quirk_invalid_message.dbc";
constexpr const char* kInvalidSignal = "quirk_invalid_signal.dbc";
constexpr const char* kDuplicate = "quirk_duplicate.dbc";
constexpr const char* kSyntax = "quirk_syntax.dbc";

TEST(DbcQuirkExtendedId, ReadsAnIdAbove0x7FFWithoutBit31AsExtended) {
  const DbcDatabase db = load_quirks(kExtendedId);
  ASSERT_EQ(db.warnings.size(), 1U);
  EXPECT_EQ(db.warnings[0].kind, DbcWarningKind::kExtendedIdWithoutFlag);
  EXPECT_EQ(db.warnings[0].text,
            at(kExtendedId, 7,
               "BO_ NO_FLAG: id 274923520 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000); "
               "read as extended id 0x10630000 (as if written 2422407168)"));
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"STANDARD", "NO_FLAG", "FLAGGED"}));
  const Message* m = db.find_message(0x10630000, true);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->name, "NO_FLAG");
  EXPECT_EQ(signal_names(*m), (std::vector<std::string>{"DOOR", "ANGLE"}));
  EXPECT_EQ(m->comment, "referred to as the file writes the id");
  EXPECT_EQ(db.find_message(0x10630000, false), nullptr);
  EXPECT_EQ(db.find_message(0x7D0, true)->name, "FLAGGED");
}

TEST(DbcQuirkExtendedId, DecodesTheFrameOnItsExtendedId) {
  DbcCodec codec(load_quirks(kExtendedId));
  const std::vector<std::uint8_t> payload{0x01, 0, 0, 0, 0, 0, 0, 0};
  const DecodedFrame d = codec.decode(CanFrame::make(0x10630000, payload, true));
  ASSERT_EQ(d.status, DecodeStatus::kOk);
  EXPECT_DOUBLE_EQ(*d.get("DOOR"), 1.0);
}

TEST(DbcQuirkDigitName, ReadsNamesThatStartWithADigitWhereverTheyAppear) {
  const DbcDatabase db = load_quirks(kDigitName);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(5, DbcWarningKind::kNameStartsWithDigit));
  EXPECT_EQ(db.warnings[0].text,
            at(kDigitName, 4, "BO_ 1275: name '2017_5' starts with a digit; read as the name '2017_5'"));
  EXPECT_EQ(db.warnings[2].text,
            at(kDigitName, 11, "BO_ 854: expected message name, got '356'; read as the name '356'"));
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"2017_5", "STEERING_ALT", "356"}));
  const Signal* counter = db.find_message("STEERING_ALT")->find_signal("0_COUNTER");
  ASSERT_NE(counter, nullptr);
  EXPECT_EQ(counter->start_bit, 35);
  EXPECT_EQ(counter->comment, "rolling counter");  // CM_ and VAL_ refer to it by the same name
  EXPECT_EQ(counter->value_descriptions.at(0), "zero");
}

TEST(DbcQuirkSignalFit, DropsMotorolaAndIntelSignalsThatRunPastTheMessage) {
  const DbcDatabase db = load_quirks(kSignalFit);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(2, DbcWarningKind::kSignalDoesNotFit));
  EXPECT_EQ(db.warnings[0].text,
            at(kSignalFit, 6,
               "SG_ NEW_SIGNAL_4: 30 bits from start bit 55 (Motorola) do not fit in message 'CAM_KEEP_ALIVE_1' "
               "of 8 bytes; signal dropped"));
  EXPECT_EQ(db.warnings[0].dropped_signals, 1U);
  EXPECT_EQ(signal_names(*db.find_message("CAM_KEEP_ALIVE_1")),
            (std::vector<std::string>{"NEW_SIGNAL_1", "NEW_SIGNAL_5"}));
  EXPECT_EQ(signal_names(*db.find_message("DETECTION")), (std::vector<std::string>{"TARGET_OK"}));
  // The BA_ about the dropped TARGET_OUT is not reported again as a missing signal.
  EXPECT_EQ(db.warnings.size(), 2U);
}

TEST(DbcQuirkMissingSemicolon, EndsTheStatementWhereTheNextSectionStarts) {
  const DbcDatabase db = load_quirks(kMissingSemicolon);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(3, DbcWarningKind::kMissingSemicolon));
  EXPECT_EQ(db.warnings[0].text,
            at(kMissingSemicolon, 8, "CM_: expected ';', got 'BO_'; read the statement as ending at line 7"));
  EXPECT_EQ(db.comment, "Front target");
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"TRACK_A_0", "CLUSTER_F"}));
  EXPECT_EQ(db.find_message("CLUSTER_F")->find_signal("LONG_DIST")->value_descriptions.at(1), "near");
  EXPECT_EQ(db.find_message("TRACK_A_0")->find_signal("LONG_DIST")->value_descriptions.at(1), "near");
}

TEST(DbcQuirkInvalidMessage, DropsAMessageWithAnImpossibleIdOrLengthAndItsSignals) {
  const DbcDatabase db = load_quirks(kInvalidMessage);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(2, DbcWarningKind::kInvalidMessage));
  EXPECT_EQ(db.warnings[0].text,
            at(kInvalidMessage, 7,
               "BO_ BDB1F01_14: id 1075054137 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000); "
               "nor does it fit 29 bits: message dropped with its signals (2 signals)"));
  EXPECT_EQ(db.warnings[0].dropped_messages, 1U);
  EXPECT_EQ(db.warnings[0].dropped_signals, 2U);
  EXPECT_EQ(db.warnings[1].dropped_signals, 1U);
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"KEPT"}));
  EXPECT_EQ(signal_names(db.messages[0]), (std::vector<std::string>{"A"}));
}

TEST(DbcQuirkInvalidSignal, DropsSignalsThatCannotBeDecodedAsWritten) {
  const DbcDatabase db = load_quirks(kInvalidSignal);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(4, DbcWarningKind::kInvalidSignal));
  EXPECT_EQ(db.warnings[0].text, at(kInvalidSignal, 6, "SG_ ZERO_FACTOR: factor must not be 0; signal dropped"));
  EXPECT_EQ(db.warnings[2].text,
            at(kInvalidSignal, 12,
               "SG_ ONLY_IN_1: multiplexed signal in message 'NO_MUX' without a multiplexor (M); signal dropped"));
  EXPECT_EQ(db.warnings[3].text,
            at(kInvalidSignal, 14,
               "SIG_VALTYPE_ HALF_FLOAT: a float signal must be 32 bits, not 16; signal 'HALF_FLOAT' dropped (its "
               "value type is unknown)"));
  EXPECT_EQ(signal_names(*db.find_message("SIGNALS")), (std::vector<std::string>{"OK"}));
  EXPECT_EQ(signal_names(*db.find_message("NO_MUX")), (std::vector<std::string>{"ALWAYS"}));
}

TEST(DbcQuirkDuplicate, KeepsTheFirstMessageOfAnIdAndTheFirstSignalOfAName) {
  const DbcDatabase db = load_quirks(kDuplicate);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(2, DbcWarningKind::kDuplicate));
  EXPECT_EQ(db.warnings[0].text, at(kDuplicate, 6, "SG_ A: duplicate signal in message 'FIRST'; signal dropped"));
  EXPECT_EQ(db.warnings[1].text, at(kDuplicate, 8,
                                    "BO_ SECOND: id 100 already used by message 'FIRST'; message dropped with its "
                                    "signals (1 signal)"));
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"FIRST"}));
  ASSERT_EQ(db.messages[0].signals.size(), 1U);
  EXPECT_EQ(db.messages[0].signals[0].start_bit, 0);
}

TEST(DbcQuirkSyntax, SkipsABadStatementAndDropsWhatItDefined) {
  const DbcDatabase db = load_quirks(kSyntax);
  EXPECT_EQ(kinds(db), std::vector<DbcWarningKind>(4, DbcWarningKind::kMalformedStatement));
  EXPECT_EQ(db.warnings[0].text,
            at(kSyntax, 6,
               "SG_ BAD_ORDER: expected byte order 0 (Motorola) or 1 (Intel), got '2'; skipped line 6, signal "
               "dropped"));
  EXPECT_EQ(db.warnings[1].text,
            at(kSyntax, 9,
               "unexpected character 0x24 outside a string; skipped line 9, message dropped with its signals (1 "
               "signal)"));
  EXPECT_EQ(db.warnings[2].text,
            at(kSyntax, 12, "unexpected 'this' at the start of a statement (not a DBC keyword); skipped line 12"));
  EXPECT_EQ(db.warnings[3].text,
            at(kSyntax, 16, "unterminated string (line 17 starts a statement); skipped line 16"));
  // The SG_ after the dropped BO_ does not land in GOOD; LAST, after the open quote, is read.
  EXPECT_EQ(message_names(db), (std::vector<std::string>{"GOOD", "AFTER", "LAST"}));
  EXPECT_EQ(signal_names(db.messages[0]), (std::vector<std::string>{"A", "B"}));
  EXPECT_EQ(signal_names(*db.find_message("LAST")), (std::vector<std::string>{"E"}));
}

// Strict parsing: each quirk is the error it would be without the leniency, at the same line.
struct StrictCase {
  const char* name;  ///< the test's name
  const char* file;
  int line;
  const char* error;
};

const StrictCase kStrictCases[] = {
    {"ExtendedIdIsTheElevenBitError", kExtendedId, 7,
     "BO_ NO_FLAG: id 274923520 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000)"},
    {"DigitNameIsAMalformedNumber", kDigitName, 4, "malformed number '2017_...'"},
    {"SignalFitIsTheFitError", kSignalFit, 6,
     "SG_ NEW_SIGNAL_4: 30 bits from start bit 55 (Motorola) do not fit in message 'CAM_KEEP_ALIVE_1' of 8 bytes"},
    {"MissingSemicolonIsTheExpectedSemicolonError", kMissingSemicolon, 8, "CM_: expected ';', got 'BO_'"},
    {"InvalidMessageIsTheRangeError", kInvalidMessage, 7,
     "BO_ BDB1F01_14: id 1075054137 exceeds the 11-bit range (extended ids carry bit 31, 0x80000000)"},
    {"InvalidSignalIsTheSignalError", kInvalidSignal, 6, "SG_ ZERO_FACTOR: factor must not be 0"},
    {"DuplicateIsTheDuplicateError", kDuplicate, 6, "SG_ A: duplicate signal in message 'FIRST'"},
    // The text is split into tokens before it is parsed, so the stray character comes first.
    {"SyntaxIsTheLexersError", kSyntax, 9, "unexpected character 0x24 outside a string"},
};

class DbcQuirkStrict : public ::testing::TestWithParam<StrictCase> {};

TEST_P(DbcQuirkStrict, IsTheQuirksError) {
  const StrictCase& c = GetParam();
  EXPECT_EQ(strict_error(c.file), at(c.file, c.line, c.error));
}

INSTANTIATE_TEST_SUITE_P(EveryQuirkFile, DbcQuirkStrict, ::testing::ValuesIn(kStrictCases),
                         [](const ::testing::TestParamInfo<StrictCase>& c) { return std::string(c.param.name); });

TEST(DbcQuirkSyntax, IsTheParsersErrorInStrictModeWhenTheTextSplitsIntoTokens) {
  DbcParseOptions strict;
  strict.strict = true;
  try {
    parse_dbc_string("BO_ 100 GOOD: 8 ECU\n SG_ BAD_ORDER : 8|8@2+ (1,0) [0|255] \"\" ECU\n", "t.dbc", strict);
    FAIL() << "accepted";
  } catch (const DbcError& e) {
    EXPECT_EQ(std::string(e.what()), "t.dbc:2: SG_ BAD_ORDER: expected byte order 0 (Motorola) or 1 (Intel), got '2'");
  }
}

TEST(DbcQuirkSyntax, ReadsAFileWithBalancedMultiLineStringsTheSameInBothModes) {
  // A comment may span lines and hold a line that starts like a statement; only when some
  // quote does not pair up does the parser end strings there.
  const std::string text = "BO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\nCM_ BO_ 1 \"first\nBO_ 2 is text\";\n";
  DbcParseOptions strict;
  strict.strict = true;
  const DbcDatabase lenient = parse_dbc_string(text, "t.dbc");
  EXPECT_TRUE(lenient.warnings.empty());
  EXPECT_EQ(lenient.messages[0].comment, "first\nBO_ 2 is text");
  EXPECT_EQ(parse_dbc_string(text, "t.dbc", strict).messages[0].comment, "first\nBO_ 2 is text");
}

TEST(DbcQuirkSyntax, ReportsWhatTheLexerCouldNotReadInAStatementThatIsNotRead) {
  // Strict parsing fails on these; non-strict, the sections are skipped as always, but said.
  const DbcDatabase db = parse_dbc_string("BO_ 1 M: 8 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\n"
                                          "SG_MUL_VAL_ 1 0_SIG S 1-1;\nEV_ X: 0 [0|1] \"\" 0 1 DUMMY $ A;\n",
                                          "t.dbc");
  EXPECT_EQ(kinds(db), (std::vector<DbcWarningKind>{DbcWarningKind::kNameStartsWithDigit,
                                                    DbcWarningKind::kMalformedStatement}));
  EXPECT_EQ(db.warnings[1].text,
            "t.dbc:4: unexpected character 0x24 outside a string; ignored (in a statement that is not read)");
  EXPECT_EQ(db.messages[0].signals.size(), 1U);
}

TEST(DbcQuirks, ReferencesToMissingObjectsStayWarningsInStrictMode) {
  DbcParseOptions strict;
  strict.strict = true;
  const DbcDatabase db = parse_dbc_string("BO_ 1 M: 1 A\n SG_ S : 0|8@1+ (1,0) [0|255] \"\" A\nCM_ SG_ 1 GONE \"x\";\n",
                                          "t.dbc", strict);
  ASSERT_EQ(db.warnings.size(), 1U);
  EXPECT_EQ(db.warnings[0].kind, DbcWarningKind::kUnresolvedReference);
}

TEST(DbcQuirks, NamesEveryWarningClass) {
  EXPECT_EQ(to_string(DbcWarningKind::kExtendedIdWithoutFlag), "extended-id");
  EXPECT_EQ(to_string(DbcWarningKind::kSignalDoesNotFit), "signal-fit");
  EXPECT_EQ(to_string(DbcWarningKind::kMalformedStatement), "syntax");
}

}  // namespace
}  // namespace ddc::can
