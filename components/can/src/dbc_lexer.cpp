#include "dbc_lexer.hpp"

#include <cstdio>

#include "ddc/can/dbc.hpp"

namespace ddc::can::detail {
namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_ident_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_ident_char(char c) { return is_ident_start(c) || is_digit(c); }

class Lexer {
 public:
  Lexer(std::string_view text, std::string_view source) : text_(text), source_(source) {}

  std::vector<Token> run() {
    std::vector<Token> tokens;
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
      fail(line_, std::string("unexpected character ") + buf + " outside a string");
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
    if (is_ident_start(peek())) {
      fail(line_, "malformed number '" + token.text + std::string(1, peek()) + "...'");
    }
  }

  void lex_string(Token& token) {
    const int start_line = line_;
    ++pos_;  // opening quote
    token.kind = TokenKind::kString;
    while (true) {
      if (pos_ >= text_.size()) fail(start_line, "unterminated string");
      const char c = text_[pos_++];
      if (c == '"') return;
      if (c == '\\' && pos_ < text_.size() && (text_[pos_] == '"' || text_[pos_] == '\\')) {
        token.text.push_back(text_[pos_++]);
        continue;
      }
      if (c == '\n') {
        newline();
        token_count_on_line_ = 1;  // the string continues on this line; it is not its first token
      }
      token.text.push_back(c);
    }
  }

  std::string_view text_;
  std::string_view source_;
  std::size_t pos_ = 0;
  std::size_t line_start_ = 0;
  int line_ = 1;
  int token_count_on_line_ = 0;
};

}  // namespace

std::vector<Token> tokenize_dbc(std::string_view text, std::string_view source) {
  return Lexer(text, source).run();
}

std::string describe(const Token& token) {
  switch (token.kind) {
    case TokenKind::kEnd:
      return "end of file";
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
