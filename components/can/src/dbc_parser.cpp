// DBC text → DbcDatabase. A recursive-descent parser over the tokens of dbc_lexer; each
// statement handler consumes exactly its statement, so one bad line is reported where it is.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <unordered_map>

#include "dbc_lexer.hpp"
#include "ddc/can/can_frame.hpp"
#include "ddc/can/dbc.hpp"

namespace ddc::can {
namespace {

using detail::Token;
using detail::TokenKind;

// The pseudo message Vector tools use to hold signals that are on no frame.
constexpr std::string_view kIndependentSignalsMessage = "VECTOR__INDEPENDENT_SIG_MSG";
constexpr std::uint32_t kDbcExtendedFlag = 0x80000000U;

// Every section keyword of the DBC format. Those without a handler below are skipped.
const std::set<std::string, std::less<>>& section_keywords() {
  static const std::set<std::string, std::less<>> keywords = {
      "VERSION",      "NS_",          "NS_DESC_",   "BS_",          "BU_",
      "BO_",          "SG_",          "CM_",        "BA_DEF_",      "BA_",
      "BA_DEF_DEF_",  "VAL_",         "VAL_TABLE_", "SIG_VALTYPE_", "BO_TX_BU_",
      "EV_",          "ENVVAR_DATA_", "SGTYPE_",    "SGTYPE_VAL_",  "BA_DEF_SGTYPE_",
      "BA_SGTYPE_",   "SIG_TYPE_REF_", "SIG_GROUP_", "SIGTYPE_VALTYPE_", "BA_DEF_REL_",
      "BA_REL_",      "BA_DEF_DEF_REL_", "BU_SG_REL_", "BU_EV_REL_", "BU_BO_REL_",
      "SG_MUL_VAL_",  "CAT_DEF_",     "CAT_",       "FILTER",       "EV_DATA_"};
  return keywords;
}

bool is_section_keyword(const Token& t) {
  return t.kind == TokenKind::kIdentifier && section_keywords().count(t.text) != 0;
}

// Looks like a keyword of a DBC extension we do not know (all caps, digits, underscores).
bool looks_like_keyword(const Token& t) {
  if (t.kind != TokenKind::kIdentifier) return false;
  return std::all_of(t.text.begin(), t.text.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

class Parser {
 public:
  Parser(std::vector<Token> tokens, std::string_view source)
      : tokens_(std::move(tokens)), source_(source) {}

  DbcDatabase run() {
    db_.source = std::string(source_);
    while (peek().kind != TokenKind::kEnd) statement();
    finish();
    return std::move(db_);
  }

 private:
  // ---- token access ---------------------------------------------------------------------
  const Token& peek() const { return tokens_[pos_]; }
  const Token& next() {
    const Token& t = tokens_[pos_];
    if (t.kind != TokenKind::kEnd) ++pos_;
    return t;
  }

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw DbcError(std::string(source_) + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail_expected(const std::string& what, const Token& got) const {
    fail(got.line, context_ + ": expected " + what + ", got " + describe(got));
  }

  void expect_punct(char c) {
    const Token& t = next();
    if (!t.is_punct(c)) fail_expected(std::string("'") + c + "'", t);
  }
  bool accept_punct(char c) {
    if (!peek().is_punct(c)) return false;
    ++pos_;
    return true;
  }
  const Token& expect(TokenKind kind, const std::string& what) {
    const Token& t = next();
    if (t.kind != kind) fail_expected(what, t);
    return t;
  }
  std::string expect_identifier(const std::string& what) {
    return expect(TokenKind::kIdentifier, what).text;
  }
  std::string expect_string(const std::string& what) { return expect(TokenKind::kString, what).text; }

  double to_double(const Token& t, const std::string& what) const {
    std::string_view s = t.text;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    double value = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(value)) {
      fail(t.line, context_ + ": " + what + " '" + t.text + "' is not a finite number");
    }
    return value;
  }
  double expect_double(const std::string& what) {
    return to_double(expect(TokenKind::kNumber, what), what);
  }
  std::int64_t to_int64(const Token& t, const std::string& what) const {
    std::string_view s = t.text;
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    std::int64_t value = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec != std::errc() || ptr != s.data() + s.size()) {
      fail(t.line, context_ + ": " + what + " '" + t.text + "' is not an integer in range");
    }
    return value;
  }
  std::int64_t expect_int(const std::string& what) {
    return to_int64(expect(TokenKind::kNumber, what), what);
  }
  std::uint32_t expect_message_id() {
    const Token& t = expect(TokenKind::kNumber, "message id");
    const std::int64_t v = to_int64(t, "message id");
    if (v < 0 || v > 0xFFFFFFFFLL) fail(t.line, context_ + ": message id " + t.text + " out of range");
    return static_cast<std::uint32_t>(v);
  }

  // Skips an unknown or unsupported statement: up to and including ';', or up to the next
  // line that starts with a section keyword (for statements without a terminator).
  void skip_statement() {
    next();  // the keyword itself
    while (peek().kind != TokenKind::kEnd) {
      if (peek().first_on_line && is_section_keyword(peek())) return;
      if (next().is_punct(';')) return;
    }
  }

  // ---- statements -----------------------------------------------------------------------
  void statement() {
    const Token& t = peek();
    if (t.kind != TokenKind::kIdentifier) {
      fail(t.line, "unexpected " + describe(t) + " at the start of a statement");
    }
    context_ = t.text;
    using Handler = void (Parser::*)();
    static const std::unordered_map<std::string, Handler> handlers = {
        {"VERSION", &Parser::version},       {"NS_", &Parser::new_symbols},
        {"BS_", &Parser::bit_timing},        {"BU_", &Parser::nodes},
        {"BO_", &Parser::message},           {"SG_", &Parser::signal},
        {"CM_", &Parser::comment},           {"BA_DEF_", &Parser::attribute_definition},
        {"BA_DEF_DEF_", &Parser::attribute_default}, {"BA_", &Parser::attribute_value},
        {"VAL_", &Parser::value_descriptions}, {"VAL_TABLE_", &Parser::value_table},
        {"SIG_VALTYPE_", &Parser::signal_value_type}, {"BO_TX_BU_", &Parser::message_transmitters},
    };
    const auto it = handlers.find(t.text);
    if (it != handlers.end()) {
      (this->*(it->second))();
    } else if (looks_like_keyword(t)) {
      skip_statement();
    } else {
      fail(t.line, "unexpected '" + t.text + "' at the start of a statement (not a DBC keyword)");
    }
  }

  void version() {
    next();
    db_.version = expect_string("version string");
  }

  // NS_ : followed by an indented list of symbol names; ends at the first unindented line.
  void new_symbols() {
    const int line = next().line;
    expect_punct(':');
    while (peek().kind != TokenKind::kEnd && (peek().line == line || peek().column > 0)) next();
  }

  // BS_: [baudrate : btr1 , btr2] — obsolete; everything on its line is ignored.
  void bit_timing() {
    const int line = next().line;
    expect_punct(':');
    while (peek().kind != TokenKind::kEnd && peek().line == line) next();
  }

  // BU_: names on its line, continued on indented lines (as tesla_can.dbc writes them).
  void nodes() {
    const int line = next().line;
    expect_punct(':');
    while (peek().kind == TokenKind::kIdentifier && !is_section_keyword(peek()) &&
           (peek().line == line || peek().column > 0)) {
      const std::string name = next().text;
      if (db_.find_node(name) == nullptr) db_.nodes.push_back(Node{name, {}, {}});
    }
  }

  void value_table() {
    next();
    const std::string name = expect_identifier("value table name");
    context_ = "VAL_TABLE_ " + name;
    db_.value_tables[name] = value_list();
  }

  // (integer "label")* ;
  ValueDescriptions value_list() {
    ValueDescriptions values;
    while (!accept_punct(';')) {
      const Token& t = next();
      if (t.kind != TokenKind::kNumber) fail_expected("a value or ';'", t);
      const std::int64_t raw = to_int64(t, "value");
      values[raw] = expect_string("a label string");
    }
    return values;
  }

  void message() {
    const Token& keyword = next();
    const std::uint32_t dbc_id = expect_message_id();
    const std::string name = expect_identifier("message name");
    context_ = "BO_ " + name;
    expect_punct(':');
    const std::int64_t length = expect_int("message length");
    Message m;
    m.name = name;
    m.line = keyword.line;
    if (peek().kind == TokenKind::kIdentifier && peek().line == keyword.line) m.transmitter = next().text;
    if (name == kIndependentSignalsMessage) {  // signals on no frame: parse, then drop
      current_message_ = nullptr;
      ignored_message_ = true;
      return;
    }
    ignored_message_ = false;
    m.extended = (dbc_id & kDbcExtendedFlag) != 0;
    m.id = dbc_id & ~kDbcExtendedFlag;
    if (m.id > (m.extended ? kExtendedIdMax : kStandardIdMax)) {
      fail(keyword.line, context_ + ": id " + std::to_string(dbc_id) + " exceeds the " +
                             (m.extended ? "29" : "11") +
                             "-bit range (extended ids carry bit 31, 0x80000000)");
    }
    if (length < 0 || !is_valid_length(static_cast<std::size_t>(length), true)) {
      fail(keyword.line, context_ + ": length " + std::to_string(length) +
                             " is not a CAN or CAN FD payload length");
    }
    m.length = static_cast<std::size_t>(length);
    if (message_index_.count(dbc_id) != 0) {
      fail(keyword.line, context_ + ": id " + std::to_string(dbc_id) + " already used by message '" +
                             db_.messages[message_index_.at(dbc_id)].name + "'");
    }
    message_index_[dbc_id] = db_.messages.size();
    db_.messages.push_back(std::move(m));
    current_message_ = &db_.messages.back();
  }

  void signal() {
    const Token& keyword = next();
    if (current_message_ == nullptr && !ignored_message_) fail(keyword.line, "SG_ outside a BO_ message");
    Signal s;
    s.line = keyword.line;
    s.name = expect_identifier("signal name");
    context_ = "SG_ " + s.name;
    if (peek().kind == TokenKind::kIdentifier) multiplex_indicator(next(), s);
    expect_punct(':');
    const std::int64_t start = expect_int("start bit");
    expect_punct('|');
    const std::int64_t length = expect_int("bit length");
    expect_punct('@');
    const Token& order = expect(TokenKind::kNumber, "byte order 0 (Motorola) or 1 (Intel)");
    if (order.text != "0" && order.text != "1") fail_expected("byte order 0 (Motorola) or 1 (Intel)", order);
    s.byte_order = order.text == "1" ? ByteOrder::kLittleEndian : ByteOrder::kBigEndian;
    const Token& sign = next();
    if (!sign.is_punct('+') && !sign.is_punct('-')) fail_expected("'+' (unsigned) or '-' (signed)", sign);
    s.is_signed = sign.is_punct('-');
    expect_punct('(');
    s.factor = expect_double("factor");
    expect_punct(',');
    s.offset = expect_double("offset");
    expect_punct(')');
    expect_punct('[');
    s.min = expect_double("minimum");
    expect_punct('|');
    s.max = expect_double("maximum");
    expect_punct(']');
    s.unit = expect_string("unit string");
    receivers(keyword.line, s);

    if (length < 1 || length > 64) fail(keyword.line, context_ + ": bit length " + std::to_string(length) + " not in 1..64");
    if (start < 0 || start >= static_cast<std::int64_t>(kFdMaxLength * 8)) {
      fail(keyword.line, context_ + ": start bit " + std::to_string(start) + " not in 0..511");
    }
    if (s.factor == 0) fail(keyword.line, context_ + ": factor must not be 0");
    s.start_bit = static_cast<int>(start);
    s.length = static_cast<int>(length);
    if (ignored_message_) return;
    check_fits(*current_message_, s);
    if (current_message_->find_signal(s.name) != nullptr) {
      fail(keyword.line, context_ + ": duplicate signal in message '" + current_message_->name + "'");
    }
    current_message_->signals.push_back(std::move(s));
  }

  // "M" = multiplexor, "m3" = present when the multiplexor is 3, "m3M" = both (extended).
  void multiplex_indicator(const Token& t, Signal& s) {
    const std::string& text = t.text;
    if (text == "M") {
      s.is_multiplexor = true;
      return;
    }
    std::size_t end = text.size();
    if (text.size() >= 2 && text.back() == 'M') {
      s.is_multiplexor = true;
      --end;
    }
    if (text.size() < 2 || text[0] != 'm' || end < 2 ||
        !std::all_of(text.begin() + 1, text.begin() + static_cast<std::ptrdiff_t>(end),
                     [](char c) { return c >= '0' && c <= '9'; })) {
      fail(t.line, context_ + ": bad multiplexer indicator '" + text + "' (expected M, mN or mNM)");
    }
    std::uint64_t value = 0;
    const auto [ptr, ec] = std::from_chars(text.data() + 1, text.data() + end, value);
    if (ec != std::errc() || ptr != text.data() + end) {
      fail(t.line, context_ + ": multiplexer value in '" + text + "' out of range");
    }
    s.multiplexer_value = value;
  }

  // Receivers run to the end of the SG_ line, separated by commas (some tools use spaces).
  void receivers(int line, Signal& s) {
    while (peek().kind != TokenKind::kEnd && peek().line == line && !peek().first_on_line) {
      const Token& t = next();
      if (t.is_punct(',')) continue;
      if (t.kind != TokenKind::kIdentifier) fail_expected("a receiver node name", t);
      s.receivers.push_back(t.text);
    }
  }

  void check_fits(const Message& m, const Signal& s) const {
    const std::int64_t bits = static_cast<std::int64_t>(m.length) * 8;
    std::int64_t last = 0;  // highest byte-linear bit the signal touches
    if (s.byte_order == ByteOrder::kLittleEndian) {
      last = std::int64_t{s.start_bit} + s.length - 1;
    } else {
      // Motorola: count from the MSB in big-endian linear order (byte 0 bit 7 = 0).
      const std::int64_t msb_linear = (s.start_bit / 8) * 8 + (7 - s.start_bit % 8);
      last = msb_linear + s.length - 1;
    }
    if (last >= bits) {
      fail(s.line, "SG_ " + s.name + ": " + std::to_string(s.length) + " bits from start bit " +
                       std::to_string(s.start_bit) +
                       (s.byte_order == ByteOrder::kLittleEndian ? " (Intel)" : " (Motorola)") +
                       " do not fit in message '" + m.name + "' of " + std::to_string(m.length) +
                       " bytes");
    }
  }

  void message_transmitters() {
    next();
    const std::uint32_t id = expect_message_id();
    Message* m = message_by_id(id, peek().line);
    expect_punct(':');
    while (!accept_punct(';')) {
      const Token& t = next();
      if (t.is_punct(',')) continue;
      if (t.kind != TokenKind::kIdentifier) fail_expected("a node name or ';'", t);
      if (m != nullptr) m->senders.push_back(t.text);
    }
  }

  void comment() {
    next();
    const Token& t = peek();
    if (t.kind == TokenKind::kString) {
      db_.comment = next().text;
    } else if (t.is_identifier("BU_")) {
      next();
      const Token& name = expect(TokenKind::kIdentifier, "node name");
      Node* node = node_by_name(name);
      const std::string text = expect_string("comment string");
      if (node != nullptr) node->comment = text;
    } else if (t.is_identifier("BO_")) {
      next();
      const int line = peek().line;
      Message* m = message_by_id(expect_message_id(), line);
      const std::string text = expect_string("comment string");
      if (m != nullptr) m->comment = text;
    } else if (t.is_identifier("SG_")) {
      next();
      Signal* s = signal_ref();
      const std::string text = expect_string("comment string");
      if (s != nullptr) s->comment = text;
    } else if (t.is_identifier("EV_")) {
      next();
      expect_identifier("environment variable name");
      expect_string("comment string");
    } else {
      fail_expected("a comment string or BU_/BO_/SG_/EV_", t);
    }
    expect_punct(';');
  }

  void attribute_definition() {
    next();
    AttributeDefinition def;
    const Token& t = peek();
    if (t.is_identifier("BU_")) def.scope = AttributeScope::kNode;
    else if (t.is_identifier("BO_")) def.scope = AttributeScope::kMessage;
    else if (t.is_identifier("SG_")) def.scope = AttributeScope::kSignal;
    else if (t.is_identifier("EV_")) def.scope = AttributeScope::kEnvironmentVariable;
    if (def.scope != AttributeScope::kNetwork) next();
    const int line = peek().line;
    def.name = expect_string("attribute name string");
    context_ = "BA_DEF_ \"" + def.name + "\"";
    const std::string type = expect_identifier("attribute type INT, HEX, FLOAT, STRING or ENUM");
    if (type == "INT" || type == "HEX" || type == "FLOAT") {
      def.type = type == "INT" ? AttributeType::kInt : type == "HEX" ? AttributeType::kHex : AttributeType::kFloat;
      def.min = expect_double("minimum");
      def.max = expect_double("maximum");
    } else if (type == "STRING") {
      def.type = AttributeType::kString;
    } else if (type == "ENUM") {
      def.type = AttributeType::kEnum;
      while (peek().kind == TokenKind::kString) {
        def.enum_values.push_back(next().text);
        if (!accept_punct(',')) break;
      }
    } else {
      fail(line, context_ + ": unknown attribute type '" + type + "' (expected INT, HEX, FLOAT, STRING or ENUM)");
    }
    expect_punct(';');
    if (db_.find_attribute_definition(def.name) != nullptr) {
      fail(line, context_ + ": attribute defined twice");
    }
    db_.attribute_definitions.push_back(std::move(def));
  }

  // A value token converted by the definition's type. Without a definition numbers stay
  // numbers (integer if integral) and strings stay strings.
  AttributeValue attribute_literal(const AttributeDefinition* def) {
    const Token& t = next();
    if (t.kind != TokenKind::kNumber && t.kind != TokenKind::kString) fail_expected("an attribute value", t);
    if (def == nullptr) {
      if (t.kind == TokenKind::kString) return t.text;
      const double d = to_double(t, "attribute value");
      if (std::floor(d) == d && std::abs(d) < 9.0e15) return static_cast<std::int64_t>(d);
      return d;
    }
    switch (def->type) {
      case AttributeType::kString:
        if (t.kind != TokenKind::kString) fail_expected("a string value", t);
        return t.text;
      case AttributeType::kFloat:
        if (t.kind != TokenKind::kNumber) fail_expected("a number", t);
        return to_double(t, "attribute value");
      case AttributeType::kEnum:
        if (t.kind == TokenKind::kString) {  // BA_DEF_DEF_ gives the label, BA_ the index
          const auto it = std::find(def->enum_values.begin(), def->enum_values.end(), t.text);
          if (it == def->enum_values.end()) {
            fail(t.line, context_ + ": '" + t.text + "' is not one of the ENUM labels");
          }
          return static_cast<std::int64_t>(it - def->enum_values.begin());
        }
        [[fallthrough]];
      case AttributeType::kInt:
      case AttributeType::kHex: {
        if (t.kind != TokenKind::kNumber) fail_expected("an integer", t);
        const double d = to_double(t, "attribute value");
        if (std::floor(d) != d || std::abs(d) > 9.0e18) {
          fail(t.line, context_ + ": value '" + t.text + "' is not an integer");
        }
        return static_cast<std::int64_t>(d);
      }
    }
    return std::int64_t{0};
  }

  void attribute_default() {
    next();
    const int line = peek().line;
    const std::string name = expect_string("attribute name string");
    context_ = "BA_DEF_DEF_ \"" + name + "\"";
    AttributeDefinition* def = definition(name);
    if (def == nullptr) fail(line, context_ + ": attribute has no BA_DEF_");
    def->default_value = attribute_literal(def);
    expect_punct(';');
  }

  void attribute_value() {
    next();
    const int line = peek().line;
    const std::string name = expect_string("attribute name string");
    context_ = "BA_ \"" + name + "\"";
    const AttributeDefinition* def = db_.find_attribute_definition(name);
    AttributeMap* target = &db_.attributes;
    const Token& t = peek();
    if (t.is_identifier("BU_")) {
      next();
      Node* node = node_by_name(expect(TokenKind::kIdentifier, "node name"));
      target = node != nullptr ? &node->attributes : nullptr;
    } else if (t.is_identifier("BO_")) {
      next();
      Message* m = message_by_id(expect_message_id(), line);
      target = m != nullptr ? &m->attributes : nullptr;
    } else if (t.is_identifier("SG_")) {
      next();
      Signal* s = signal_ref();
      target = s != nullptr ? &s->attributes : nullptr;
    } else if (t.is_identifier("EV_")) {
      next();
      expect_identifier("environment variable name");
      target = nullptr;
    }
    AttributeValue value = attribute_literal(def);
    expect_punct(';');
    if (target != nullptr) (*target)[name] = std::move(value);
  }

  // VAL_ <id> <signal> (value "label")* ;  or  VAL_ <env var> ... ; (environment: ignored)
  void value_descriptions() {
    if (tokens_[pos_ + 1].kind == TokenKind::kIdentifier) {
      skip_statement();
      return;
    }
    next();
    Signal* s = signal_ref();
    ValueDescriptions values = value_list();
    if (s != nullptr) s->value_descriptions = std::move(values);
  }

  // SIG_VALTYPE_ <id> <signal> [:] 1|2 ;
  void signal_value_type() {
    next();
    Signal* s = signal_ref();
    accept_punct(':');
    const Token& t = expect(TokenKind::kNumber, "value type 0, 1 (float) or 2 (double)");
    const std::int64_t type = to_int64(t, "value type");
    expect_punct(';');
    if (s == nullptr) return;
    if (type == 0) {
      s->value_type = ValueType::kInteger;
    } else if (type == 1 || type == 2) {
      const int bits = type == 1 ? 32 : 64;
      if (s->length != bits) {
        fail(t.line, "SIG_VALTYPE_ " + s->name + ": a " + (type == 1 ? "float" : "double") +
                         " signal must be " + std::to_string(bits) + " bits, not " + std::to_string(s->length));
      }
      s->value_type = type == 1 ? ValueType::kFloat32 : ValueType::kFloat64;
    } else {
      fail(t.line, "SIG_VALTYPE_ " + s->name + ": value type " + t.text + " not 0, 1 or 2");
    }
  }

  // ---- references to objects defined earlier ----------------------------------------------
  Message* message_by_id(std::uint32_t dbc_id, int line) {
    const auto it = message_index_.find(dbc_id);
    if (it != message_index_.end()) return &db_.messages[it->second];
    if ((dbc_id & ~kDbcExtendedFlag) != (0xC0000000U & ~kDbcExtendedFlag)) {  // independent signals: silent
      warn(line, context_ + ": no message with id " + std::to_string(dbc_id) + "; ignored");
    }
    return nullptr;
  }

  // Real databases (opendbc's among them) refer to signals that were since removed; such
  // statements are kept out of the model and reported, not fatal.
  void warn(int line, const std::string& what) {
    db_.warnings.push_back(std::string(source_) + ":" + std::to_string(line) + ": " + what);
  }

  AttributeDefinition* definition(std::string_view name) {
    for (AttributeDefinition& d : db_.attribute_definitions) {
      if (d.name == name) return &d;
    }
    return nullptr;
  }

  Node* node_by_name(const Token& name) {
    for (Node& n : db_.nodes) {
      if (n.name == name.text) return &n;
    }
    warn(name.line, context_ + ": no node '" + name.text + "' in BU_; ignored");
    return nullptr;
  }

  // <message id> <signal name>; nullptr (statement ignored) if either does not exist.
  Signal* signal_ref() {
    const int line = peek().line;
    Message* m = message_by_id(expect_message_id(), line);
    const Token& name = expect(TokenKind::kIdentifier, "signal name");
    if (m == nullptr) return nullptr;
    for (Signal& s : m->signals) {
      if (s.name == name.text) return &s;
    }
    warn(name.line, context_ + ": message '" + m->name + "' has no signal '" + name.text + "'; ignored");
    return nullptr;
  }

  void finish() {
    for (const Message& m : db_.messages) {
      const Signal* mux = m.multiplexor();
      for (const Signal& s : m.signals) {
        if (s.multiplexer_value && mux == nullptr) {
          fail(s.line, "SG_ " + s.name + ": multiplexed signal in message '" + m.name + "' without a multiplexor (M)");
        }
      }
    }
    db_.build_index();
  }

  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  std::string_view source_;
  std::string context_;  // statement being parsed, for error messages
  DbcDatabase db_;
  Message* current_message_ = nullptr;  // stable: messages only grow between BO_ and its SG_s
  bool ignored_message_ = false;
  std::unordered_map<std::uint32_t, std::size_t> message_index_;  // DBC id (with flag) → index
};

}  // namespace

DbcDatabase parse_dbc_string(std::string_view text, std::string_view source_name) {
  return Parser(detail::tokenize_dbc(text, source_name), source_name).run();
}

DbcDatabase parse_dbc(std::istream& in, std::string_view source_name) {
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw DbcError(std::string(source_name) + ": read error");
  return parse_dbc_string(text.str(), source_name);
}

DbcDatabase load_dbc(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DbcError(path + ": cannot open DBC file");
  return parse_dbc(in, path);
}

}  // namespace ddc::can
