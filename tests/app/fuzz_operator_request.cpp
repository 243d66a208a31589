// libFuzzer target: the daemon's untrusted text lines other than its config. Byte 0 selects:
//  0: the operator socket's server side. The rest is what a client wrote: complete lines
//     ('\n'-terminated) go through answer_request_line, as the session gives them (a segment
//     longer than kMaxLineBytes is the oversize refusal, after which the client is dropped).
//     Every reply is one line of valid JSON, an object with a boolean "ok" and, when false, a
//     non-empty "error"; every line is counted in requests, a line that is not a JSON object
//     with a string "cmd" also in bad_requests (checked against an independent reading), an
//     "id" is echoed. The handler stands in for the daemon's (status, goto, refusals, one that
//     throws, one that breaks the contract by answering with an array). Each reply is then read
//     as the `hoverlink` client reads it (summary line, status text).
//  1: the simulator's ready line (parse_ready_line), one line per '\n': a line it accepts has a
//     pty, a host and a port in 1..65535, all from the line.
//  2: the client's reading of a reply line: parsed as operator_request does, then the summary
//     and the status text, which must read any JSON without throwing.
// Nothing may crash, throw out of the functions under test, or show UB (ASan, UBSan).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>

#include "../fuzz/invariant.hpp"
#include "app/operator_client.hpp"
#include "app/operator_server.hpp"
#include "app/sim_process.hpp"

namespace {

using hoverlink::fuzz::require;

using hoverlink::app::OperatorServer;
using hoverlink::app::OperatorServerStats;
using nlohmann::json;

// Like the daemon's handle_operator: reads "cmd" and the goto fields, refuses what it does not
// know, naming it. Plus two handlers that break the rules, which the server must absorb.
json handler(const json& request) {
  const std::string cmd = request.value("cmd", "");
  if (cmd == "status") {
    return {{"ok", true},
            {"mode", "disarmed"},
            {"state", {{"position_m", {0.0, 0.0, 0.05}}}},
            {"command", {{"flags", 0}}},
            {"link", {{"alive", false}}}};
  }
  if (cmd == "goto") {
    for (const char* key : {"x", "y", "z"}) {
      if (!request.contains(key) || !request[key].is_number()) {
        return {{"ok", false},
                {"error", "goto needs numbers \"x\", \"y\", \"z\" (m, world frame)"}};
      }
    }
    return {{"ok", true},
            {"message", "going to " + request["x"].dump() + ", " + request["y"].dump() + ", " +
                            request["z"].dump()}};
  }
  if (cmd == "boom") {
    throw std::runtime_error("handler exploded on " + request.dump());
  }
  if (cmd == "array") {
    return json::array({1, 2});
  }
  if (cmd == "arm" || cmd == "takeoff" || cmd == "land" || cmd == "disarm" || cmd == "kill") {
    return {{"ok", false}, {"error", cmd + " refused: no fresh mocap"}};
  }
  return {{"ok", false},
          {"error", "unknown command \"" + cmd +
                        "\"; commands: arm, takeoff, land, disarm, kill, goto, status"}};
}

// The client's side of a reply: must read anything without throwing.
void read_as_client(const json& reply) {
  const auto summary = hoverlink::app::summarize_reply("cmd", reply);
  require(!summary.text.empty(), "a reply summary says something");
  const std::string status = hoverlink::app::format_status(reply);
  require(!status.empty(), "a status text");
}

void server_side(std::string_view input) {
  OperatorServerStats stats;
  std::size_t start = 0;
  while (start < input.size()) {
    const std::size_t newline = input.find('\n', start);
    const std::size_t end = newline == std::string_view::npos ? input.size() : newline;
    const std::string_view line = input.substr(start, end - start);
    const bool oversize = line.size() > OperatorServer::kMaxLineBytes;
    if (newline == std::string_view::npos && !oversize) {
      break;  // an incomplete line: the session waits for the rest
    }
    const OperatorServerStats before = stats;
    const std::string reply = hoverlink::app::answer_request_line(line, handler, stats);

    require(!reply.empty() && reply.back() == '\n' && reply.find('\n') == reply.size() - 1,
            "a reply is exactly one line");
    const json answer = json::parse(reply, nullptr, false);
    require(!answer.is_discarded() && answer.is_object(), "a reply is a JSON object");
    require(answer.contains("ok") && answer["ok"].is_boolean(), "a reply has a boolean \"ok\"");
    if (!answer["ok"].get<bool>()) {
      require(answer.contains("error") && answer["error"].is_string() &&
                  !answer["error"].get<std::string>().empty(),
              "a refusal says why");
    }
    if (oversize) {
      require(stats.oversize_lines == before.oversize_lines + 1 &&
                  stats.requests == before.requests && !answer["ok"].get<bool>(),
              "an oversize line is refused and counted");
      return;  // the client is dropped
    }
    // An independent reading of the line.
    std::string_view text = line;
    while (!text.empty() && text.back() == '\r') {
      text.remove_suffix(1);
    }
    const json request = json::parse(text, nullptr, false);
    const bool well_formed = !request.is_discarded() && request.is_object() &&
                             request.contains("cmd") && request["cmd"].is_string();
    require(stats.requests == before.requests + 1, "every line is counted");
    require(stats.bad_requests == before.bad_requests + (well_formed ? 0 : 1),
            "a malformed line, and only that, is a bad request");
    if (!well_formed) {
      require(!answer["ok"].get<bool>(), "a malformed line is refused");
    } else if (request.contains("id")) {
      require(answer.contains("id") && answer["id"] == request["id"], "the id is echoed");
    }
    read_as_client(answer);
    start = end + 1;
  }
}

void ready_lines(std::string_view input) {
  std::size_t start = 0;
  while (start <= input.size()) {
    const std::size_t newline = input.find('\n', start);
    const std::size_t end = newline == std::string_view::npos ? input.size() : newline;
    const std::string line(input.substr(start, end - start));
    const auto ready = hoverlink::app::parse_ready_line(line);
    if (ready) {
      require(ready->line == line, "the ready line is kept");
      require(!ready->pty.empty() && !ready->natnet_host.empty() && ready->natnet_port != 0,
              "a ready line has a pty, a host and a port");
      require(line.find(ready->pty) != std::string::npos &&
                  line.find(ready->natnet_host) != std::string::npos,
              "pty and host come from the line");
    }
    if (newline == std::string_view::npos) {
      break;
    }
    start = newline + 1;
  }
}

void client_side(std::string_view input) {
  // operator_request: the first line, parsed; not JSON or not an object is its runtime_error.
  const std::string_view line = input.substr(0, input.find('\n'));
  const json reply = json::parse(line, nullptr, false);
  if (reply.is_discarded()) {
    return;
  }
  read_as_client(reply);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  static const bool quiet = [] {
    spdlog::set_level(spdlog::level::off);  // the server logs each handler exception
    return true;
  }();
  (void)quiet;
  const std::string_view input(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 3) {
    case 0:
      server_side(input);
      break;
    case 1:
      ready_lines(input);
      break;
    default:
      client_side(input);
      break;
  }
  return 0;
}
