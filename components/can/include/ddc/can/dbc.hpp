#pragma once
/// @file dbc.hpp
/// @brief The DBC data model (messages, signals, nodes, attributes) and its text parser.
///
/// The parser reads the sections real vehicles' databases contain (VERSION, NS_, BS_, BU_,
/// VAL_TABLE_, BO_, SG_ incl. multiplexing, BO_TX_BU_, CM_, BA_DEF_, BA_DEF_DEF_, BA_, VAL_,
/// SIG_VALTYPE_) and skips every other section (EV_, SIG_GROUP_, SG_MUL_VAL_, CAT_, ...)
/// without failing. Errors and warnings name "source:line: what".
///
/// Real databases bend the grammar. By default the parser does what opendbc's parser and
/// cantools (non-strict) do: it keeps every well-formed message and signal and reports each
/// quirk as a DbcWarning saying what was assumed or dropped. A quirk either has one reading,
/// documented on DbcWarningKind, or its item is dropped; a signal is never decoded from a
/// guessed layout. DbcParseOptions::strict turns every quirk back into a DbcError.

#include <cstdint>
#include <istream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <variant>
#include <vector>

namespace ddc::can {

/// Malformed DBC text; the message starts with "source:line: ".
class DbcError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The classes of quirk the parser reports, and what it does with each in non-strict mode.
enum class DbcWarningKind {
  /// CM_/BA_/VAL_/SIG_VALTYPE_/BO_TX_BU_ names a message, signal or node that does not exist:
  /// the statement is ignored. Reported in strict mode too (never an error).
  kUnresolvedReference,
  /// BO_ id above 0x7FF without bit 31 (0x80000000): no standard frame has it, so it is read
  /// as the 29-bit extended id it fits in.
  kExtendedIdWithoutFlag,
  /// A message, signal or node name that starts with a digit (`BO_ 1275 2017_5`, `SG_
  /// 0_COUNTER`, also where CM_/BA_/VAL_ refer to it) or is only digits in a message or signal
  /// name's place (`BO_ 854 356:`): read as that name (opendbc's `\w+` does the same).
  kNameStartsWithDigit,
  /// A signal whose bits run past the message's length (Intel or Motorola): the signal is
  /// dropped from its message, since any decode of it would read bytes the frame lacks.
  kSignalDoesNotFit,
  /// A ';'-terminated statement ends without ';' and the next line starts a new section: the
  /// statement is read as ending there.
  kMissingSemicolon,
  /// A BO_ whose id exceeds 29 bits or whose length is no CAN / CAN FD payload length: the
  /// message is dropped with every SG_ that follows it.
  kInvalidMessage,
  /// A SG_ with a bit length outside 1..64, a start bit outside 0..511 or factor 0, a
  /// multiplexed signal (mN) in a message without exactly one multiplexor (M), or a
  /// SIG_VALTYPE_ that does not fit its length or is not 0, 1 or 2: the signal is dropped.
  kInvalidSignal,
  /// A second BO_ with an id already used, a second SG_ of the same name in one message: the
  /// later one is dropped (with its signals, for a message). A second BA_DEF_ of a name is
  /// reported as kMalformedStatement and ignored.
  kDuplicate,
  /// Anything else that does not follow the grammar (a stray token or character, an
  /// unterminated string, an unknown attribute type, ...): the statement is skipped up to the
  /// next line that starts with a section keyword (when quotes do not pair up, a string that
  /// spans lines ends before a line that starts a statement). A skipped BO_ drops its message and its
  /// signals, a skipped SG_ its signal, a skipped SIG_VALTYPE_ the signal it names.
  kMalformedStatement,
};

/// Short, stable name of a warning class ("extended-id", "signal-fit", ...).
std::string_view to_string(DbcWarningKind kind);

/// One quirk of the source text and what the parser did about it.
struct DbcWarning {
  DbcWarningKind kind = DbcWarningKind::kMalformedStatement;
  int line = 0;                      ///< line in the source the quirk is on
  std::string text;                  ///< "source:line: what; what was assumed or dropped"
  std::size_t dropped_messages = 0;  ///< BO_ statements not in DbcDatabase::messages because of it
  std::size_t dropped_signals = 0;   ///< SG_ statements not in any message's signals because of it
};

/// Parser options.
struct DbcParseOptions {
  /// Throw DbcError at the first quirk instead of warning (for authors checking their own
  /// files). References to missing objects stay warnings.
  bool strict = false;
};

/// Bit numbering of a signal. Intel (@1): start bit is the LSB, bits grow upwards through
/// the bytes. Motorola (@0): start bit is the MSB in DBC's "sawtooth" numbering
/// (bit 7 of byte 0 is 7, bit 0 of byte 1 is 8), bits run MSB-first into the next byte.
enum class ByteOrder { kLittleEndian, kBigEndian };

/// How the raw bits are read: an integer (then factor/offset) or an IEEE float (SIG_VALTYPE_).
enum class ValueType { kInteger, kFloat32, kFloat64 };

/// Attribute value: INT/HEX/ENUM (index) as integer, FLOAT as double, STRING as string.
using AttributeValue = std::variant<std::int64_t, double, std::string>;

/// Which objects an attribute definition applies to (BA_DEF_ [BU_|BO_|SG_|EV_]).
enum class AttributeScope { kNetwork, kNode, kMessage, kSignal, kEnvironmentVariable };

/// BA_DEF_ value type.
enum class AttributeType { kInt, kHex, kFloat, kString, kEnum };

/// One BA_DEF_ (with its BA_DEF_DEF_ default, if any).
struct AttributeDefinition {
  std::string name;
  AttributeScope scope = AttributeScope::kNetwork;
  AttributeType type = AttributeType::kInt;
  double min = 0;                        ///< INT/HEX/FLOAT lower bound (0 and 0 = unbounded)
  double max = 0;                        ///< INT/HEX/FLOAT upper bound
  std::vector<std::string> enum_values;  ///< ENUM labels, index = value
  std::optional<AttributeValue> default_value;
};

/// Attribute values of one object, by attribute name.
using AttributeMap = std::map<std::string, AttributeValue, std::less<>>;

/// Raw value → label (VAL_ / VAL_TABLE_).
using ValueDescriptions = std::map<std::int64_t, std::string>;

struct Signal {
  std::string name;
  int start_bit = 0;  ///< DBC start bit (LSB for Intel, MSB for Motorola; see ByteOrder)
  int length = 0;     ///< bits, 1..64
  ByteOrder byte_order = ByteOrder::kLittleEndian;
  bool is_signed = false;  ///< two's complement raw value (DBC '-')
  ValueType value_type = ValueType::kInteger;
  double factor = 1;  ///< physical = raw * factor + offset
  double offset = 0;
  double min = 0;  ///< physical range; min == max == 0 means "not given" (DBC convention)
  double max = 0;
  std::string unit;
  std::vector<std::string> receivers;
  bool is_multiplexor = false;  ///< this signal selects which multiplexed signals are present
  /// Present only when the message's multiplexor has this raw value (DBC "mN").
  std::optional<std::uint64_t> multiplexer_value;
  ValueDescriptions value_descriptions;
  std::string comment;
  AttributeMap attributes;
  int line = 0;  ///< line of the SG_ in the source (for later error messages)

  /// True if a [min|max] range was given (not the "0|0" placeholder).
  bool has_range() const { return min != 0 || max != 0; }
};

struct Message {
  std::uint32_t id = 0;  ///< frame id without the DBC 0x80000000 extended flag
  bool extended = false; ///< 29-bit id (DBC id had bit 31 set)
  std::string name;
  std::size_t length = 0;  ///< payload [bytes] (the BO_ "DLC" field, 0..64)
  std::string transmitter;
  std::vector<std::string> senders;  ///< BO_TX_BU_ additional transmitters
  std::vector<Signal> signals;
  std::string comment;
  AttributeMap attributes;
  int line = 0;

  /// nullptr if the message has no signal of that name.
  const Signal* find_signal(std::string_view signal_name) const;
  /// The plain multiplexor signal ("M"), or nullptr.
  const Signal* multiplexor() const;
};

struct Node {
  std::string name;
  std::string comment;
  AttributeMap attributes;
};

class DbcDatabase {
 public:
  std::string version;
  std::string source;   ///< file name or label given to the parser
  std::string comment;  ///< network comment (CM_ "...";)
  std::vector<Node> nodes;
  std::vector<Message> messages;
  std::map<std::string, ValueDescriptions, std::less<>> value_tables;
  std::vector<AttributeDefinition> attribute_definitions;
  AttributeMap attributes;  ///< network attributes
  /// Quirks of the source and what was assumed or dropped for each, in source order.
  std::vector<DbcWarning> warnings;

  /// Rebuilds the id/name indices; call after editing `messages` by hand (the parser does).
  void build_index();
  /// nullptr if no message has this id.
  const Message* find_message(std::uint32_t id, bool extended) const;
  const Message* find_message(std::string_view name) const;
  const Node* find_node(std::string_view name) const;
  const AttributeDefinition* find_attribute_definition(std::string_view name) const;

  /// The value of `name` on an object's attribute map, else the definition's default, else
  /// nullopt. ENUM values are returned as their label (string).
  std::optional<AttributeValue> attribute(const AttributeMap& object, std::string_view name) const;
  /// @p message's send period, GenMsgCycleTime [ms]; nullopt when unset, not a number or not
  /// positive (0 is the usual default: no cyclic message).
  std::optional<double> cycle_time_ms(const Message& message) const;

 private:
  std::unordered_map<std::uint64_t, std::size_t> by_id_;
  std::unordered_map<std::string, std::size_t> by_name_;
};

/// Parses DBC text. `source_name` is used in messages ("source:line: ..."). Quirks are listed
/// in DbcDatabase::warnings (see DbcWarningKind); with `options.strict` each quirk throws
/// DbcError instead (malformed sections, duplicate messages or signals, signals that do not
/// fit in their message, ...).
DbcDatabase parse_dbc(std::istream& in, std::string_view source_name, const DbcParseOptions& options = {});
/// Parses DBC text held in memory.
DbcDatabase parse_dbc_string(std::string_view text, std::string_view source_name,
                             const DbcParseOptions& options = {});
/// Opens and parses a DBC file; throws DbcError naming the path if it cannot be read.
DbcDatabase load_dbc(const std::string& path, const DbcParseOptions& options = {});

}  // namespace ddc::can
