// DBC text → DbcDatabase. A recursive-descent parser over the tokens of dbc_lexer; each
// statement handler consumes exactly its statement, so one bad line is reported where it is.
// Non-strict, a statement that fails is skipped up to the next line that starts a section
// (and its message or signal dropped), and the quirks with one reading are read that way;
// every such case is a DbcWarning (see DbcWarningKind in dbc.hpp).

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <optional>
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

// What the SG_ lines after the last BO_ belong to.
enum class SignalTarget { kNone, kMessage, kIndependent, kDroppedMessage };

class Parser {
 public:
  Parser(std::vector<Token> tokens, std::string_view source, const DbcParseOptions& options)
      : tokens_(std::move(tokens)), source_(source), options_(options) {}

  DbcDatabase run() {
    db_.source = std::string(source_);
    while (peek().kind != TokenKind::kEnd) statement();
    finish();
    return std::move(db_);
  }

 private:
  // ---- token access ---------------------------------------------------------------------
  const Token& peek() const { return tokens_[pos_]; }
  // The next token of the statement being parsed; a lexer error fails the statement.
  const Token& next() {
    const Token& t = tokens_[pos_];
    if (t.kind != TokenKind::kEnd) ++pos_;
    if (t.kind == TokenKind::kError) fail(t.line, t.text);
    return t;
  }
  // `t` is used as a name: one that starts with a digit is read as that name, with its warning.
  const Token& name_token(const Token& t) {
    if (t.starts_with_digit) {
      quirk(DbcWarningKind::kNameStartsWithDigit, t.line,
            context_ + ": name '" + t.text + "' starts with a digit", "read as the name '" + t.text + "'");
    }
    return t;
  }
  // A new statement starts here: a section keyword first on its line, or the end.
  bool at_statement_start() const {
    return peek().kind == TokenKind::kEnd || (peek().first_on_line && is_section_keyword(peek()));
  }

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw DbcError(std::string(source_) + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail_expected(const std::string& what, const Token& got) const {
    if (got.kind == TokenKind::kError) fail(got.line, got.text);
    if (got.starts_with_digit) {  // "2017_5" where no name goes: the lexer's strict error
      const std::size_t end = got.text.find_first_not_of("0123456789");
      fail(got.line, "malformed number '" + got.text.substr(0, end + 1) + "...'");
    }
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
    return kind == TokenKind::kIdentifier ? name_token(t) : t;
  }
  std::string expect_identifier(const std::string& what) {
    return expect(TokenKind::kIdentifier, what).text;
  }
  // A message or signal name. Some files use names that are only digits ("BO_ 854 356:");
  // in a name's place such a number can only be the name.
  const Token& expect_name(const std::string& what) {
    if (peek().kind == TokenKind::kNumber && !options_.strict &&
        std::all_of(peek().text.begin(), peek().text.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      const Token& t = next();
      quirk(DbcWarningKind::kNameStartsWithDigit, t.line, context_ + ": expected " + what + ", got '" + t.text + "'",
            "read as the name '" + t.text + "'");
      return t;
    }
    return expect(TokenKind::kIdentifier, what);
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

  // The ';' that ends a statement. A statement cut short by the next section (the ';'
  // forgotten) is read as ending there.
  void expect_end() {
    if (accept_punct(';')) return;
    if (at_statement_start()) {
      missing_semicolon("';'");
      return;
    }
    fail_expected("';'", next());
  }
  void missing_semicolon(const std::string& expected) {
    quirk(DbcWarningKind::kMissingSemicolon, peek().line,
          context_ + ": expected " + expected + ", got " + describe(peek()),
          "read the statement as ending at line " + std::to_string(tokens_[pos_ - 1].line));
  }

  // Skips an unknown or unsupported statement: up to and including ';', or up to the next
  // line that starts with a section keyword (for statements without a terminator).
  void skip_statement() {
    ++pos_;  // the keyword itself
    while (!at_statement_start()) {
      if (skip_token().is_punct(';')) return;
    }
  }
  // One token of a statement that is not read. What the lexer could not read is still
  // reported (strict parsing fails there), though nothing of it is used.
  const Token& skip_token() {
    const Token& t = tokens_[pos_++];
    if (t.kind == TokenKind::kError) {
      quirk(DbcWarningKind::kMalformedStatement, t.line, t.text, "ignored (in a statement that is not read)");
    }
    if (t.starts_with_digit) {
      quirk(DbcWarningKind::kNameStartsWithDigit, t.line, "name '" + t.text + "' starts with a digit",
            "ignored (in a statement that is not read)");
    }
    return t;
  }
  void skip_to_next_statement() {
    while (!at_statement_start()) ++pos_;
  }

  // ---- statements -----------------------------------------------------------------------
  void statement() {
    const std::size_t start = pos_;
    failing_signal_ = {};
    message_id_ = std::nullopt;
    try {
      dispatch();
    } catch (const DbcError& e) {
      if (options_.strict) throw;
      recover(start, e.what());
    }
  }

  // Non-strict: the statement at `start` failed. Skip it up to the next line that starts a
  // section and drop what it defined, so nothing that follows is read against a wrong context.
  void recover(std::size_t start, const std::string& error) {
    const Token& keyword = tokens_[start];
    pos_ = start + 1;
    skip_to_next_statement();
    const int last_line = tokens_[pos_ - 1].line;
    const std::string lines = last_line > keyword.line
                                  ? "lines " + std::to_string(keyword.line) + "-" + std::to_string(last_line)
                                  : "line " + std::to_string(keyword.line);
    DbcWarning w;
    w.kind = DbcWarningKind::kMalformedStatement;
    w.line = keyword.line;
    w.text = error + "; skipped " + lines;
    if (keyword.is_identifier("BO_")) {
      w.text += ", message dropped with its signals";
      w.dropped_messages = 1;
      if (message_id_) dropped_message_ids_.insert(*message_id_);
      begin_dropped_message(std::move(w));
      return;
    }
    if (keyword.is_identifier("SG_") && signal_target_ != SignalTarget::kIndependent) {
      w.text += ", signal dropped";
      w.dropped_signals = 1;
      if (current_message_ != nullptr && tokens_[start + 1].kind == TokenKind::kIdentifier) {
        remember_dropped(*current_message_, tokens_[start + 1].text);
      }
    } else if (failing_signal_.message != nullptr) {
      w.text += ", signal '" + failing_signal_.name + "' dropped (its value type is unknown)";
      w.dropped_signals = erase_signal(*failing_signal_.message, failing_signal_.name);
      remember_dropped(*failing_signal_.message, failing_signal_.name);
    }
    db_.warnings.push_back(std::move(w));
  }

  // Quirk with one reading (or a drop the caller does): strict, the error; else the warning.
  void quirk(DbcWarningKind kind, int line, const std::string& error, const std::string& assumed,
             std::size_t dropped_messages = 0, std::size_t dropped_signals = 0) {
    if (options_.strict) fail(line, error);
    db_.warnings.push_back(DbcWarning{kind, line, prefix(line) + error + "; " + assumed, dropped_messages,
                                      dropped_signals});
  }
  std::string prefix(int line) const { return std::string(source_) + ":" + std::to_string(line) + ": "; }

  // The SG_ lines that follow belong to a message that was dropped by warning `w`.
  void begin_dropped_message(DbcWarning w) {
    db_.warnings.push_back(std::move(w));
    dropped_message_warning_ = db_.warnings.size() - 1;
    signal_target_ = SignalTarget::kDroppedMessage;
    current_message_ = nullptr;
  }

  static std::size_t erase_signal(Message& m, const std::string& name) {
    const auto it = std::find_if(m.signals.begin(), m.signals.end(), [&](const Signal& s) { return s.name == name; });
    if (it == m.signals.end()) return 0;
    m.signals.erase(it);
    return 1;
  }

  // Later statements about a dropped message or signal are ignored without another warning:
  // the drop was reported.
  void remember_dropped(const Message& m, const std::string& signal_name) {
    dropped_signals_.emplace(&m - db_.messages.data(), signal_name);
  }
  bool was_dropped(const Message& m, const std::string& signal_name) const {
    return dropped_signals_.count({&m - db_.messages.data(), signal_name}) != 0;
  }

  void dispatch() {
    const Token& t = peek();
    if (t.kind == TokenKind::kError) fail(t.line, t.text);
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
    while (peek().kind != TokenKind::kEnd && (peek().line == line || peek().column > 0)) skip_token();
  }

  // BS_: [baudrate : btr1 , btr2] — obsolete; everything on its line is ignored.
  void bit_timing() {
    const int line = next().line;
    expect_punct(':');
    while (peek().kind != TokenKind::kEnd && peek().line == line) skip_token();
  }

  // BU_: names on its line, continued on indented lines (as tesla_can.dbc writes them).
  void nodes() {
    const int line = next().line;
    expect_punct(':');
    while (peek().kind == TokenKind::kIdentifier && !is_section_keyword(peek()) &&
           (peek().line == line || peek().column > 0)) {
      const std::string name = name_token(next()).text;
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
      if (at_statement_start()) {
        missing_semicolon("a value or ';'");
        break;
      }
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
    message_id_ = dbc_id;
    context_ = "BO_ " + std::to_string(dbc_id);
    const std::string name = expect_name("message name").text;
    context_ = "BO_ " + name;
    expect_punct(':');
    const std::int64_t length = expect_int("message length");
    Message m;
    m.name = name;
    m.line = keyword.line;
    if (peek().kind == TokenKind::kIdentifier && peek().line == keyword.line) m.transmitter = name_token(next()).text;
    current_message_ = nullptr;
    if (name == kIndependentSignalsMessage) {  // signals on no frame: parse, then drop
      signal_target_ = SignalTarget::kIndependent;
      return;
    }
    m.extended = (dbc_id & kDbcExtendedFlag) != 0;
    m.id = dbc_id & ~kDbcExtendedFlag;
    const bool flagged = m.extended;
    const auto id_error = [&] {
      return context_ + ": id " + std::to_string(dbc_id) + " exceeds the " + (flagged ? "29" : "11") +
             "-bit range (extended ids carry bit 31, 0x80000000)";
    };
    if (!m.extended && m.id > kStandardIdMax && m.id <= kExtendedIdMax) {
      m.extended = true;  // no standard frame has this id: the file left out the flag
      quirk(DbcWarningKind::kExtendedIdWithoutFlag, keyword.line, id_error(),
            "read as extended id " + hex(m.id) + " (as if written " + std::to_string(m.id | kDbcExtendedFlag) + ")");
    }
    if (m.id > (m.extended ? kExtendedIdMax : kStandardIdMax)) {
      drop_message(DbcWarningKind::kInvalidMessage, keyword.line, id_error(),
                   flagged ? "" : "nor does it fit 29 bits");
      return;
    }
    if (length < 0 || !is_valid_length(static_cast<std::size_t>(length), true)) {
      drop_message(DbcWarningKind::kInvalidMessage, keyword.line,
                   context_ + ": length " + std::to_string(length) + " is not a CAN or CAN FD payload length");
      return;
    }
    m.length = static_cast<std::size_t>(length);
    const std::uint32_t key = m.extended ? (m.id | kDbcExtendedFlag) : m.id;
    if (const auto it = message_index_.find(key); it != message_index_.end()) {
      drop_message(DbcWarningKind::kDuplicate, keyword.line,
                   context_ + ": id " + std::to_string(dbc_id) + " already used by message '" +
                       db_.messages[it->second].name + "'");
      return;
    }
    // References use the id as the file writes it, and the flagged form of a read-as-extended id.
    message_index_[key] = db_.messages.size();
    message_index_[dbc_id] = db_.messages.size();
    db_.messages.push_back(std::move(m));
    current_message_ = &db_.messages.back();
    signal_target_ = SignalTarget::kMessage;
  }

  // The BO_ just read has no defensible reading: drop it and the SG_ lines that follow.
  void drop_message(DbcWarningKind kind, int line, const std::string& error, const std::string& why = "") {
    if (options_.strict) fail(line, error);
    dropped_message_ids_.insert(*message_id_);
    const std::string reason = why.empty() ? "" : why + ": ";
    begin_dropped_message(
        DbcWarning{kind, line, prefix(line) + error + "; " + reason + "message dropped with its signals", 1, 0});
  }

  // The SG_ just read cannot be decoded as written: drop it.
  void drop_signal(DbcWarningKind kind, int line, const std::string& error, const Message& m, const std::string& name) {
    quirk(kind, line, error, "signal dropped", 0, 1);
    remember_dropped(m, name);
  }

  static std::string hex(std::uint32_t v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%X", static_cast<unsigned>(v));
    return buf;
  }

  void signal() {
    const Token& keyword = next();
    if (signal_target_ == SignalTarget::kDroppedMessage) {  // counted, not read
      while (!at_statement_start() && peek().line == keyword.line) ++pos_;
      ++db_.warnings[dropped_message_warning_].dropped_signals;
      return;
    }
    if (signal_target_ == SignalTarget::kNone) fail(keyword.line, "SG_ outside a BO_ message");
    Signal s;
    s.line = keyword.line;
    s.name = expect_name("signal name").text;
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

    const bool independent = signal_target_ == SignalTarget::kIndependent;
    const auto invalid = [&](const std::string& error) {
      if (independent) fail(keyword.line, error);  // reported as a skipped statement, nothing to drop
      drop_signal(DbcWarningKind::kInvalidSignal, keyword.line, error, *current_message_, s.name);
    };
    if (length < 1 || length > 64) return invalid(context_ + ": bit length " + std::to_string(length) + " not in 1..64");
    if (start < 0 || start >= static_cast<std::int64_t>(kFdMaxLength * 8)) {
      return invalid(context_ + ": start bit " + std::to_string(start) + " not in 0..511");
    }
    if (s.factor == 0) return invalid(context_ + ": factor must not be 0");
    s.start_bit = static_cast<int>(start);
    s.length = static_cast<int>(length);
    if (independent) return;
    if (const std::string error = fit_error(*current_message_, s); !error.empty()) {
      return drop_signal(DbcWarningKind::kSignalDoesNotFit, keyword.line, error, *current_message_, s.name);
    }
    if (current_message_->find_signal(s.name) != nullptr) {
      return drop_signal(DbcWarningKind::kDuplicate, keyword.line,
                         context_ + ": duplicate signal in message '" + current_message_->name + "'",
                         *current_message_, s.name);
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
      s.receivers.push_back(name_token(t).text);
    }
  }

  // Empty if the signal's bits lie inside the message, else why not.
  static std::string fit_error(const Message& m, const Signal& s) {
    const std::int64_t bits = static_cast<std::int64_t>(m.length) * 8;
    std::int64_t last = 0;  // highest byte-linear bit the signal touches
    if (s.byte_order == ByteOrder::kLittleEndian) {
      last = std::int64_t{s.start_bit} + s.length - 1;
    } else {
      // Motorola: count from the MSB in big-endian linear order (byte 0 bit 7 = 0).
      const std::int64_t msb_linear = (s.start_bit / 8) * 8 + (7 - s.start_bit % 8);
      last = msb_linear + s.length - 1;
    }
    if (last < bits) return {};
    return "SG_ " + s.name + ": " + std::to_string(s.length) + " bits from start bit " + std::to_string(s.start_bit) +
           (s.byte_order == ByteOrder::kLittleEndian ? " (Intel)" : " (Motorola)") + " do not fit in message '" +
           m.name + "' of " + std::to_string(m.length) + " bytes";
  }

  void message_transmitters() {
    next();
    const std::uint32_t id = expect_message_id();
    Message* m = message_by_id(id, peek().line);
    expect_punct(':');
    while (!accept_punct(';')) {
      if (at_statement_start()) {
        missing_semicolon("a node name or ';'");
        break;
      }
      const Token& t = next();
      if (t.is_punct(',')) continue;
      if (t.kind != TokenKind::kIdentifier) fail_expected("a node name or ';'", t);
      if (m != nullptr) m->senders.push_back(name_token(t).text);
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
    expect_end();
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
    expect_end();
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
    AttributeValue value = attribute_literal(def);
    expect_end();
    def->default_value = std::move(value);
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
    expect_end();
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
    const int line = peek().line;
    Message* m = nullptr;
    Signal* s = signal_ref(&m);
    if (s != nullptr) failing_signal_ = {m, s->name};  // a statement that fails from here drops it
    accept_punct(':');
    const Token& t = expect(TokenKind::kNumber, "value type 0, 1 (float) or 2 (double)");
    const std::int64_t type = to_int64(t, "value type");
    expect_end();
    if (s == nullptr) return;
    failing_signal_ = {};
    if (type == 0) {
      s->value_type = ValueType::kInteger;
      return;
    }
    std::string error;
    if (type == 1 || type == 2) {
      const int bits = type == 1 ? 32 : 64;
      if (s->length == bits) {
        s->value_type = type == 1 ? ValueType::kFloat32 : ValueType::kFloat64;
        return;
      }
      error = "SIG_VALTYPE_ " + s->name + ": a " + (type == 1 ? "float" : "double") + " signal must be " +
              std::to_string(bits) + " bits, not " + std::to_string(s->length);
    } else {
      error = "SIG_VALTYPE_ " + s->name + ": value type " + t.text + " not 0, 1 or 2";
    }
    const std::string name = s->name;
    quirk(DbcWarningKind::kInvalidSignal, line, error, "signal '" + name + "' dropped (its value type is unknown)", 0,
          erase_signal(*m, name));
    remember_dropped(*m, name);
  }

  // ---- references to objects defined earlier ----------------------------------------------
  Message* message_by_id(std::uint32_t dbc_id, int line) {
    const auto it = message_index_.find(dbc_id);
    if (it != message_index_.end()) return &db_.messages[it->second];
    if (dropped_message_ids_.count(dbc_id) != 0) return nullptr;  // its drop was reported
    if ((dbc_id & ~kDbcExtendedFlag) != (0xC0000000U & ~kDbcExtendedFlag)) {  // independent signals: silent
      warn(line, context_ + ": no message with id " + std::to_string(dbc_id) + "; ignored");
    }
    return nullptr;
  }

  // Real databases (opendbc's among them) refer to signals that were since removed; such
  // statements are kept out of the model and reported, not fatal.
  void warn(int line, const std::string& what) {
    db_.warnings.push_back(DbcWarning{DbcWarningKind::kUnresolvedReference, line, prefix(line) + what, 0, 0});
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
  Signal* signal_ref(Message** message = nullptr) {
    const int line = peek().line;
    Message* m = message_by_id(expect_message_id(), line);
    if (message != nullptr) *message = m;
    const Token& name = expect_name("signal name");
    if (m == nullptr) return nullptr;
    for (Signal& s : m->signals) {
      if (s.name == name.text) return &s;
    }
    if (was_dropped(*m, name.text)) return nullptr;  // its drop was reported
    warn(name.line, context_ + ": message '" + m->name + "' has no signal '" + name.text + "'; ignored");
    return nullptr;
  }

  void finish() {
    for (Message& m : db_.messages) {
      // mN needs exactly one plain multiplexor to be read against.
      const auto multiplexors = std::count_if(m.signals.begin(), m.signals.end(), [](const Signal& s) {
        return s.is_multiplexor && !s.multiplexer_value;
      });
      if (multiplexors == 1) continue;
      const std::string problem = multiplexors == 0 ? "without a multiplexor (M)" : "with more than one multiplexor (M)";
      for (std::size_t i = 0; i < m.signals.size();) {
        const Signal& s = m.signals[i];
        if (!s.multiplexer_value) {
          ++i;
          continue;
        }
        drop_signal(DbcWarningKind::kInvalidSignal, s.line,
                    "SG_ " + s.name + ": multiplexed signal in message '" + m.name + "' " + problem, m, s.name);
        m.signals.erase(m.signals.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
    // Warnings in source order (the multiplexor check runs last).
    std::stable_sort(db_.warnings.begin(), db_.warnings.end(),
                     [](const DbcWarning& a, const DbcWarning& b) { return a.line < b.line; });
    for (DbcWarning& w : db_.warnings) {
      if (w.dropped_messages > 0) {
        w.text += " (" + std::to_string(w.dropped_signals) + (w.dropped_signals == 1 ? " signal)" : " signals)");
      }
    }
    db_.build_index();
  }

  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  std::string_view source_;
  DbcParseOptions options_;
  std::string context_;  // statement being parsed, for error messages
  DbcDatabase db_;
  Message* current_message_ = nullptr;  // stable: messages only grow between BO_ and its SG_s
  SignalTarget signal_target_ = SignalTarget::kNone;
  std::size_t dropped_message_warning_ = 0;  // the warning that counts a dropped message's SG_s
  struct SignalName {
    Message* message = nullptr;
    std::string name;
  } failing_signal_;  // the signal whose SIG_VALTYPE_ is being read
  std::unordered_map<std::uint32_t, std::size_t> message_index_;  // DBC id (with flag) → index
  std::optional<std::uint32_t> message_id_;              // id of the BO_ being read
  std::set<std::uint32_t> dropped_message_ids_;          // as written in the file
  std::set<std::pair<std::ptrdiff_t, std::string>> dropped_signals_;  // (message index, name)
};

}  // namespace

std::string_view to_string(DbcWarningKind kind) {
  switch (kind) {
    case DbcWarningKind::kUnresolvedReference:
      return "reference";
    case DbcWarningKind::kExtendedIdWithoutFlag:
      return "extended-id";
    case DbcWarningKind::kNameStartsWithDigit:
      return "digit-name";
    case DbcWarningKind::kSignalDoesNotFit:
      return "signal-fit";
    case DbcWarningKind::kMissingSemicolon:
      return "semicolon";
    case DbcWarningKind::kInvalidMessage:
      return "bad-message";
    case DbcWarningKind::kInvalidSignal:
      return "bad-signal";
    case DbcWarningKind::kDuplicate:
      return "duplicate";
    case DbcWarningKind::kMalformedStatement:
      return "syntax";
  }
  return "unknown";
}

DbcDatabase parse_dbc_string(std::string_view text, std::string_view source_name, const DbcParseOptions& options) {
  return Parser(detail::tokenize_dbc(text, source_name, options.strict), source_name, options).run();
}

DbcDatabase parse_dbc(std::istream& in, std::string_view source_name, const DbcParseOptions& options) {
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw DbcError(std::string(source_name) + ": read error");
  return parse_dbc_string(text.str(), source_name, options);
}

DbcDatabase load_dbc(const std::string& path, const DbcParseOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DbcError(path + ": cannot open DBC file");
  return parse_dbc(in, path, options);
}

}  // namespace ddc::can
