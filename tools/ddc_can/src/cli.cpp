#include "cli.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "ddc/can/candump.hpp"
#include "ddc/can/dbc_codec.hpp"
#include "ddc/can/socketcan_transport.hpp"
#include "ddc/can/udp_transport.hpp"

namespace ddc::can::cli {
namespace {

constexpr const char* kUsage =
    "usage: ddc_can <command> [options]\n"
    "  dump    --dbc FILE [--strict]            list messages and signals, then the file's warnings\n"
    "                                           and a summary (--strict: the first quirk is an error)\n"
    "  lint    FILE...                          list every warning of each DBC file; exit 4 if any\n"
    "  decode  --dbc FILE [--checks YAML] LOG   decode a candump -L log, one line per frame\n"
    "  listen  --dbc FILE [--checks YAML] --transport udp|socketcan\n"
    "          [--host ADDR] [--port N] [--interface IF] [--fd] [--count N] [--timeout S] [--log FILE]\n"
    "                                           decode live traffic (SocketCAN listen-only)\n"
    "  send    --dbc FILE [--checks YAML] --transport udp|socketcan [--host ADDR] [--port N]\n"
    "          [--interface IF] [--count N] [--period S] MESSAGE SIGNAL=VALUE...\n"
    "                                           encode and send a frame (counter/checksum filled)\n"
    "  replay  --transport udp|socketcan [--host ADDR] [--port N] [--interface IF] [--realtime] LOG\n"
    "                                           send a candump -L log (paced by its timestamps with --realtime)\n"
    "  --strict on decode, listen and send as on dump; without it they note a file's warnings on stderr\n";

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// --key value options (flags take no value) and positional arguments.
struct Arguments {
  std::map<std::string, std::string> options;
  std::set<std::string> flags;
  std::vector<std::string> positional;

  std::optional<std::string> get(const std::string& key) const {
    const auto it = options.find(key);
    if (it == options.end()) return std::nullopt;
    return it->second;
  }
  std::string require(const std::string& key) const {
    const auto v = get(key);
    if (!v) throw UsageError("missing --" + key);
    return *v;
  }
  double number(const std::string& key, double fallback) const {
    const auto v = get(key);
    return v ? parse_number(*v, "--" + key) : fallback;
  }
  static double parse_number(const std::string& text, const std::string& what) {
    double value = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || ptr != text.data() + text.size()) {
      throw UsageError(what + " = '" + text + "': not a number");
    }
    return value;
  }
};

Arguments parse_arguments(const std::vector<std::string>& args, std::size_t first,
                          const std::set<std::string>& valued, const std::set<std::string>& flags) {
  Arguments a;
  for (std::size_t i = first; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.rfind("--", 0) != 0) {
      a.positional.push_back(arg);
      continue;
    }
    const std::string key = arg.substr(2);
    if (flags.count(key) != 0) {
      a.flags.insert(key);
    } else if (valued.count(key) != 0) {
      if (i + 1 >= args.size()) throw UsageError(arg + " needs a value");
      a.options[key] = args[++i];
    } else {
      throw UsageError("unknown option " + arg);
    }
  }
  return a;
}

DbcParseOptions parse_options(const Arguments& a) {
  DbcParseOptions o;
  o.strict = a.flags.count("strict") != 0;
  return o;
}

// "x.dbc: 113 messages, 1348 signals, 2 warnings (1 extended-id, 1 signal-fit; dropped 0 messages, 1 signals)"
std::string summary(const std::string& path, const DbcDatabase& db) {
  std::size_t signals = 0;
  for (const Message& m : db.messages) signals += m.signals.size();
  std::string line = path + ": " + std::to_string(db.messages.size()) + " messages, " + std::to_string(signals) +
                     " signals, " + std::to_string(db.warnings.size()) + " warnings";
  if (db.warnings.empty()) return line;
  std::map<std::string_view, std::size_t> by_kind;
  std::size_t dropped_messages = 0;
  std::size_t dropped_signals = 0;
  for (const DbcWarning& w : db.warnings) {
    ++by_kind[to_string(w.kind)];
    dropped_messages += w.dropped_messages;
    dropped_signals += w.dropped_signals;
  }
  const char* separator = " (";
  for (const auto& [kind, count] : by_kind) {
    line += separator + std::to_string(count) + " " + std::string(kind);
    separator = ", ";
  }
  if (dropped_messages + dropped_signals > 0) {
    line += "; dropped " + std::to_string(dropped_messages) + " messages, " + std::to_string(dropped_signals) +
            " signals";
  }
  return line + ")";
}

DbcCodec load_codec(const Arguments& a) {
  DbcDatabase db = load_dbc(a.require("dbc"), parse_options(a));
  std::vector<CheckConfig> checks;
  if (const auto path = a.get("checks")) checks = load_check_config(*path);
  return DbcCodec(std::move(db), std::move(checks));
}

// The codec for a command that uses the database; its warnings noted in one line.
DbcCodec make_codec(const Arguments& a, std::ostream& err) {
  DbcCodec codec = load_codec(a);
  if (const std::size_t n = codec.database().warnings.size(); n > 0) {
    err << "ddc_can: " << n << " warnings in " << a.require("dbc") << " (ddc_can lint " << a.require("dbc")
        << " lists them)\n";
  }
  return codec;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::uint16_t port_of(const Arguments& a) {
  const double port = Arguments::parse_number(a.require("port"), "--port");
  if (port < 0 || port > 65535 || port != static_cast<double>(static_cast<int>(port))) {
    throw UsageError("--port = " + a.require("port") + ": not a port number 0..65535");
  }
  return static_cast<std::uint16_t>(port);
}

// receiving: bind to --host:--port; sending: bind ephemeral, send to --host:--port.
std::unique_ptr<CanTransport> make_transport(const Arguments& a, bool receiving) {
  const std::string kind = a.require("transport");
  if (kind == "udp") {
    UdpTransportOptions o;
    const std::string host = a.get("host").value_or("127.0.0.1");
    if (receiving) {
      o.bind_host = host;
      o.bind_port = port_of(a);
    } else {
      o.remote_host = host;
      o.remote_port = port_of(a);
    }
    return std::make_unique<UdpTransport>(o);
  }
  if (kind == "socketcan") {
    SocketCanOptions o;
    o.interface = a.get("interface").value_or("can0");
    o.listen_only = receiving;
    o.enable_fd = a.flags.count("fd") != 0;
    return std::make_unique<SocketCanTransport>(o);
  }
  throw UsageError("--transport = '" + kind + "': expected udp or socketcan");
}

// "(ts) can0 1A0 COMS_WHEEL_SPEED ok WHEEL_SPEED=12.34 km/h, WHEEL_SPEED_STATUS=0 VALID, ..."
std::string describe_frame(DbcCodec& codec, const CanFrame& frame, std::string_view interface, DecodedFrame& d) {
  std::string line = format_candump_line(frame, interface);
  line.resize(line.find('#'));  // timestamp, interface and id; the payload follows decoded
  codec.decode(frame, d);
  line += ' ';
  line += d.message != nullptr ? d.message->name : std::string("<unknown>");
  line += ' ';
  line += to_string(d.status);
  if (d.status == DecodeStatus::kCounterJump) {
    line += '(';
    line += std::to_string(d.counter_gap);
    line += " lost)";
  }
  const char* separator = " ";
  for (const SignalValue& v : d.values) {
    line += separator;
    separator = ", ";
    line += v.signal->name + "=" + format_number(v.value);
    if (!v.signal->unit.empty()) line += " " + v.signal->unit;
    const auto label = v.signal->value_descriptions.find(static_cast<std::int64_t>(v.raw));
    if (label != v.signal->value_descriptions.end()) line += " " + label->second;
  }
  return line;
}

std::string byte_order_name(const Signal& s) {
  return s.byte_order == ByteOrder::kLittleEndian ? "Intel" : "Motorola";
}

// "bytes 0-1": the payload bytes the signal occupies.
std::string byte_span(const Signal& s) {
  const int first = s.start_bit / 8;
  const int last = s.byte_order == ByteOrder::kLittleEndian
                       ? (s.start_bit + s.length - 1) / 8
                       : ((s.start_bit / 8) * 8 + (7 - s.start_bit % 8) + s.length - 1) / 8;
  return first == last ? "byte " + std::to_string(first) : "bytes " + std::to_string(first) + "-" + std::to_string(last);
}

int dump(const Arguments& a, std::ostream& out, std::ostream& err) {
  const DbcCodec codec = load_codec(a);
  const DbcDatabase& db = codec.database();
  for (const Message& m : db.messages) {
    char id[32];
    std::snprintf(id, sizeof id, "0x%X", static_cast<unsigned>(m.id));
    out << m.name << "  id " << id << (m.extended ? " (extended)" : "") << "  " << m.length << " bytes";
    if (!m.transmitter.empty()) out << "  from " << m.transmitter;
    if (const auto cycle_ms = db.cycle_time_ms(m)) out << "  cycle " << format_number(*cycle_ms) << " ms";
    out << "\n";
    for (const Signal& s : m.signals) {
      out << "  " << s.name << "  start " << s.start_bit << "  " << s.length << " bits  " << byte_order_name(s) << " ("
          << byte_span(s) << ") "
          << (s.value_type == ValueType::kFloat32   ? "float32"
              : s.value_type == ValueType::kFloat64 ? "float64"
              : s.is_signed                          ? "signed"
                                                     : "unsigned")
          << "  factor " << format_number(s.factor) << "  offset " << format_number(s.offset);
      if (s.has_range()) out << "  [" << format_number(s.min) << ", " << format_number(s.max) << "]";
      if (!s.unit.empty()) out << "  " << s.unit;
      if (s.is_multiplexor) out << "  multiplexor";
      if (s.multiplexer_value) out << "  when mux=" << *s.multiplexer_value;
      if (!s.value_descriptions.empty()) {
        out << "  values";
        for (const auto& [raw, label] : s.value_descriptions) out << " " << raw << "=" << label;
      }
      out << "\n";
    }
  }
  for (const DbcWarning& w : db.warnings) err << "warning: " << w.text << "\n";
  out << summary(a.require("dbc"), db) << "\n";
  return kExitOk;
}

// Every warning of every file (non-strict, so one quirk does not hide the next), then a
// summary per file. Exit 4 if any file has a warning, 1 if one cannot be read at all.
int lint(const Arguments& a, std::ostream& out, std::ostream& err) {
  if (a.positional.empty()) throw UsageError("lint needs at least one DBC file");
  int code = kExitOk;
  for (const std::string& path : a.positional) {
    try {
      const DbcDatabase db = load_dbc(path);
      for (const DbcWarning& w : db.warnings) out << w.text << "  [" << to_string(w.kind) << "]\n";
      out << summary(path, db) << "\n";
      if (!db.warnings.empty() && code == kExitOk) code = kExitWarnings;
    } catch (const DbcError& e) {
      err << "ddc_can lint: " << e.what() << "\n";
      code = kExitError;
    }
  }
  return code;
}

int decode(const Arguments& a, std::ostream& out, std::ostream& err) {
  if (a.positional.size() != 1) throw UsageError("decode needs exactly one LOG file");
  DbcCodec codec = make_codec(a, err);
  CandumpReader reader(a.positional[0]);
  DecodedFrame d;
  while (const auto record = reader.next()) out << describe_frame(codec, record->frame, record->interface, d) << "\n";
  return kExitOk;
}

int listen(const Arguments& a, std::ostream& out, std::ostream& err) {
  DbcCodec codec = make_codec(a, err);
  const std::unique_ptr<CanTransport> transport = make_transport(a, true);
  const double count = a.number("count", 0);
  const double timeout_s = a.number("timeout", 0);
  if (count < 0 || timeout_s < 0) throw UsageError("--count and --timeout must be >= 0");
  std::unique_ptr<CandumpWriter> log;
  if (const auto path = a.get("log")) log = std::make_unique<CandumpWriter>(*path);
  const std::string interface = a.get("transport") == "udp" ? "udp" : a.get("interface").value_or("can0");

  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  std::uint64_t received = 0;
  DecodedFrame d;
  while (count == 0 || static_cast<double>(received) < count) {
    auto wait = std::chrono::milliseconds(1000);
    if (timeout_s > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) break;
      wait = std::min(wait, left);
    }
    const ReceiveResult r = transport->receive(wait);
    if (r.status == ReceiveStatus::kClosed || r.status == ReceiveStatus::kEndOfStream) break;
    if (!r.ok()) continue;
    ++received;
    if (log) log->write(r.frame, interface);
    out << describe_frame(codec, r.frame, interface, d) << "\n" << std::flush;
  }
  const TransportStats s = transport->stats();
  if (s.malformed + s.sequence_gaps + s.out_of_order > 0) {
    err << "ddc_can listen: " << s.malformed << " malformed datagrams, " << s.sequence_gaps << " sequence gaps ("
        << s.lost << " lost), " << s.out_of_order << " out of order\n";
  }
  if (count > 0 && static_cast<double>(received) < count) {
    err << "ddc_can listen: timeout after " << timeout_s << " s: received " << received << " of " << count << " frames\n";
    return kExitTimeout;
  }
  return kExitOk;
}

int send(const Arguments& a, std::ostream& out, std::ostream& err) {
  if (a.positional.empty()) throw UsageError("send needs MESSAGE and SIGNAL=VALUE arguments");
  DbcCodec codec = make_codec(a, err);
  std::vector<std::string> names;
  std::vector<SignalInput> inputs;
  names.reserve(a.positional.size());
  for (std::size_t i = 1; i < a.positional.size(); ++i) {
    const std::string& assignment = a.positional[i];
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("'" + assignment + "': expected SIGNAL=VALUE");
    names.push_back(assignment.substr(0, eq));
    inputs.push_back({names.back(), Arguments::parse_number(assignment.substr(eq + 1), names.back())});
  }
  const double count = a.number("count", 1);
  const double period_s = a.number("period", 0.02);
  if (count < 1 || period_s < 0) throw UsageError("--count must be >= 1 and --period >= 0");
  const std::unique_ptr<CanTransport> transport = make_transport(a, false);
  for (int i = 0; i < static_cast<int>(count); ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::duration<double>(period_s));
    const CanFrame frame = codec.encode(a.positional[0], inputs);
    transport->send(frame);
    out << format_candump_line(frame, a.get("transport").value_or("")) << "\n";
  }
  return kExitOk;
}

int replay(const Arguments& a, std::ostream& out) {
  if (a.positional.size() != 1) throw UsageError("replay needs exactly one LOG file");
  std::optional<ReplayClock> clock;
  if (a.flags.count("realtime") != 0) {
    clock = ReplayClock{[] { return std::chrono::steady_clock::now().time_since_epoch(); },
                        [](std::chrono::nanoseconds d) { std::this_thread::sleep_for(d); }};
  }
  LogReplayTransport log(std::make_unique<CandumpReader>(a.positional[0]), clock);
  const std::unique_ptr<CanTransport> transport = make_transport(a, false);
  std::uint64_t sent = 0;
  while (true) {
    const ReceiveResult r = log.receive(std::chrono::milliseconds(1000));
    if (r.status == ReceiveStatus::kEndOfStream) break;
    if (!r.ok()) continue;
    transport->send(r.frame);
    ++sent;
  }
  out << "replayed " << sent << " frames from " << a.positional[0] << "\n";
  return kExitOk;
}

}  // namespace

int run(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    (args.empty() ? err : out) << kUsage;
    return args.empty() ? kExitUsage : kExitOk;
  }
  const std::string& command = args[0];
  const std::set<std::string> transport_options = {"transport", "host", "port", "interface"};
  try {
    if (command == "dump") return dump(parse_arguments(args, 1, {"dbc", "checks"}, {"strict"}), out, err);
    if (command == "lint") return lint(parse_arguments(args, 1, {}, {}), out, err);
    if (command == "decode") return decode(parse_arguments(args, 1, {"dbc", "checks"}, {"strict"}), out, err);
    if (command == "listen") {
      std::set<std::string> valued = transport_options;
      valued.insert({"dbc", "checks", "count", "timeout", "log"});
      return listen(parse_arguments(args, 1, valued, {"fd", "strict"}), out, err);
    }
    if (command == "send") {
      std::set<std::string> valued = transport_options;
      valued.insert({"dbc", "checks", "count", "period"});
      return send(parse_arguments(args, 1, valued, {"fd", "strict"}), out, err);
    }
    if (command == "replay") return replay(parse_arguments(args, 1, transport_options, {"realtime", "fd"}), out);
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    err << "ddc_can " << command << ": " << e.what() << "\n" << kUsage;
    return kExitUsage;
  } catch (const std::exception& e) {
    err << "ddc_can " << command << ": " << e.what() << "\n";
    return kExitError;
  }
}

}  // namespace ddc::can::cli
