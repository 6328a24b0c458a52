#include "dbc_lexer.hpp"

#include <algorithm>
#include <cstdio>

#include "ddc/can/dbc.hpp"

namespace ddc::can::detail {
namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_ident_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_ident_char(char c) { return is_ident_start(c) || is_digit(c); }

class Lexer {
 public:
  Lexer(std::string_view text, std::string_view source, bool strict)
      : text_(text), source_(source), strict_(strict) {}

  std::vector<Token> run() {
    std::vector<Token> tokens;
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = line_start_ = 3;  // UTF-8 byte order mark: not text
    while (true) {
      skip_space_and_comments();
      Token token;
      token.line = line_;
      token.column = static_cast<int>(pos_ - line_start_);
      token.first_on_line = token_count_on_line_ == 0;
      if (pos_ >= text_.size()) {
        tokens.push_back(std::move(token));
        return tokens;
      }
      lex_one(token);
      ++token_count_on_line_;
      tokens.push_back(std::move(token));
    }
  }

 private:
  [[noreturn]] void fail(int line, const std::string& what) const {
    throw DbcError(std::string(source_) + ":" + std::to_string(line) + ": " + what);
  }

  // Strict: the error. Otherwise the token becomes a kError the parser reports in context.
  void error(Token& token, int line, const std::string& what) const {
    if (strict_) fail(line, what);
    token.kind = TokenKind::kError;
    token.text = what;
  }

  char peek(std::size_t ahead = 0) const {
    return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0';
  }

  void newline() {
    ++line_;
    line_start_ = pos_;
    token_count_on_line_ = 0;
  }

  void skip_space_and_comments() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++pos_;
        newline();
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == '/' && peek(1) == '/') {  // vendor tools emit // comments
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else {
        return;
      }
    }
  }

  void lex_one(Token& token) {
    const char c = text_[pos_];
    if (c == '"') {
      lex_string(token);
    } else if (is_ident_start(c)) {
      const std::size_t begin = pos_;
      while (pos_ < text_.size() && is_ident_char(text_[pos_])) ++pos_;
      token.kind = TokenKind::kIdentifier;
      token.text = std::string(text_.substr(begin, pos_ - begin));
    } else if (is_digit(c) || ((c == '-' || c == '+') && (is_digit(peek(1)) || peek(1) == '.')) ||
               (c == '.' && is_digit(peek(1)))) {
      lex_number(token);
    } else if (c == ':' || c == '|' || c == '@' || c == '(' || c == ')' || c == '[' || c == ']' ||
               c == ',' || c == ';' || c == '+' || c == '-') {
      token.kind = TokenKind::kPunct;
      token.text = std::string(1, c);
      ++pos_;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(c)));
      ++pos_;
      error(token, line_, std::string("unexpected character ") + buf + " outside a string");
    }
  }

  void lex_number(Token& token) {
    const std::size_t begin = pos_;
    if (peek() == '-' || peek() == '+') ++pos_;
    while (is_digit(peek())) ++pos_;
    if (peek() == '.') {
      ++pos_;
      while (is_digit(peek())) ++pos_;
    }
    if ((peek() == 'e' || peek() == 'E') &&
        (is_digit(peek(1)) || ((peek(1) == '-' || peek(1) == '+') && is_digit(peek(2))))) {
      pos_ += 2;
      while (is_digit(peek())) ++pos_;
    }
    token.kind = TokenKind::kNumber;
    token.text = std::string(text_.substr(begin, pos_ - begin));
    if (!is_ident_start(peek())) return;
    const std::string malformed = "malformed number '" + token.text + std::string(1, peek()) + "...'";
    const bool name_like = is_digit(text_[begin]);  // no sign: could be a name such as 0_COUNTER
    while (pos_ < text_.size() && (is_ident_char(text_[pos_]) || (!name_like && text_[pos_] == '.'))) ++pos_;
    const std::string_view run = text_.substr(begin, pos_ - begin);
    if (name_like && run.find('.') == std::string_view::npos && !strict_) {
      token.kind = TokenKind::kIdentifier;
      token.text = std::string(run);
      token.starts_with_digit = true;
      return;
    }
    error(token, line_, malformed);
  }

  void lex_string(Token& token) {
    const int start_line = line_;
    const std::size_t start_pos = pos_;
    const std::size_t start_line_start = line_start_;
    const int start_count = token_count_on_line_;
    ++pos_;  // opening quote
    token.kind = TokenKind::kString;
    while (true) {
      if (pos_ >= text_.size()) {
        unterminated_ = true;
        // Non-strict: the string ends at the end of its first line, so the lines after it are
        // read as statements again.
        if (!strict_) {
          pos_ = std::min(text_.size(), text_.find('\n', start_pos));
          line_ = start_line;
          line_start_ = start_line_start;
          token_count_on_line_ = start_count;
        }
        error(token, start_line, "unterminated string");
        return;
      }
      const char c = text_[pos_++];
      if (c == '"') return;
      if (c == '\\' && pos_ < text_.size() && (text_[pos_] == '"' || text_[pos_] == '\\')) {
        token.text.push_back(text_[pos_++]);
        continue;
      }
      if (c == '\n') {
        if (cut_at_statements_ && line_starts_statement(pos_)) {
          --pos_;  // go on at this newline: the next line is a statement, not string text
          error(token, start_line,
                "unterminated string (line " + std::to_string(line_ + 1) + " starts a statement)");
          return;
        }
        newline();
        token_count_on_line_ = 1;  // the string continues on this line; it is not its first token
      }
      token.text.push_back(c);
    }
  }

  // The line at `at` starts with what looks like a section keyword ("BO_ ", " SG_ ", "CM_ ").
  bool line_starts_statement(std::size_t at) const {
    while (at < text_.size() && (text_[at] == ' ' || text_[at] == '\t')) ++at;
    const std::size_t begin = at;
    while (at < text_.size() && ((text_[at] >= 'A' && text_[at] <= 'Z') || text_[at] == '_')) ++at;
    return at - begin >= 3 && text_[at - 1] == '_' && at < text_.size() &&
           (text_[at] == ' ' || text_[at] == '\t' || text_[at] == ':');
  }

 public:
  // Set by run() when a string reached the end of the text.
  bool unterminated_ = false;
  // Quotes that do not pair up make every later string swallow statements; the second pass
  // (non-strict only) ends a string that spans lines where a line starts a statement.
  bool cut_at_statements_ = false;

 private:
  std::string_view text_;
  std::string_view source_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
  int token_count_on_line_ = 0;
  bool strict_ = false;
};

}  // namespace

std::vector<Token> tokenize_dbc(std::string_view text, std::string_view source, bool strict) {
  Lexer lexer(text, source, strict);
  std::vector<Token> tokens = lexer.run();
  if (strict || !lexer.unterminated_) return tokens;
  // Some quote does not pair up: read again, and let no string run into a statement.
  Lexer again(text, source, strict);
  again.cut_at_statements_ = true;
  return again.run();
}

std::string describe(const Token& token) {
  switch (token.kind) {
    case TokenKind::kEnd:
      return "end of file";
    case TokenKind::kError:
      return token.text;
    case TokenKind::kString:
      return "string \"" + token.text.substr(0, 40) + (token.text.size() > 40 ? "...\"" : "\"");
    case TokenKind::kNumber:
    case TokenKind::kIdentifier:
    case TokenKind::kPunct:
      break;
  }
  return "'" + token.text + "'";
}

}  // namespace ddc::can::detail
