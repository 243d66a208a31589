#include "app/console.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "common/system.hpp"

namespace hoverlink::app {
namespace {

std::size_t terminal_width() {
  winsize size{};
  if (::ioctl(STDOUT_FILENO, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) {
    return size.ws_col;
  }
  return 100;
}

// Wraps the stderr sink: status line off, log line, status line back.
class ConsoleSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  ConsoleSink(std::shared_ptr<spdlog::sinks::sink> inner, std::shared_ptr<StatusLine> status)
      : inner_(std::move(inner)), status_(std::move(status)) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    if (status_) {
      status_->erase();
    }
    inner_->log(msg);
    inner_->flush();
    if (status_) {
      status_->redraw();
    }
  }
  void flush_() override { inner_->flush(); }
  void set_pattern_(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter_(std::unique_ptr<spdlog::formatter> formatter) override {
    inner_->set_formatter(std::move(formatter));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
  std::shared_ptr<StatusLine> status_;
};

// Writes to the terminal and flushes. A failed write is not reported: the status line is a
// convenience for the operator at the terminal, and the log carries the same facts.
void write_to_terminal(const std::string& text) {
  (void)std::fputs(text.c_str(), stdout);
  (void)std::fflush(stdout);
}

// Carriage return and erase to the end of the line (ANSI EL).
constexpr const char* kEraseLine = "\r\033[K";

}  // namespace

bool stdout_is_terminal() {
  return ::isatty(STDOUT_FILENO) == 1;
}

void StatusLine::show(const std::string& text) {
  if (!enabled_) {
    return;
  }
  std::lock_guard lock(mutex_);
  text_ = text;
  const std::size_t width = terminal_width();
  if (text_.size() >= width) {
    text_.resize(width - 1);
  }
  draw_locked();
}

void StatusLine::draw_locked() {
  write_to_terminal(kEraseLine + text_);
  drawn_ = true;
}

void StatusLine::erase() {
  if (!enabled_) {
    return;
  }
  std::lock_guard lock(mutex_);
  if (drawn_) {
    write_to_terminal(kEraseLine);
  }
}

void StatusLine::redraw() {
  if (!enabled_) {
    return;
  }
  std::lock_guard lock(mutex_);
  if (drawn_) {
    draw_locked();
  }
}

void StatusLine::finish() {
  if (!enabled_) {
    return;
  }
  std::lock_guard lock(mutex_);
  if (drawn_) {
    write_to_terminal(kEraseLine);
    drawn_ = false;
  }
}

void setup_logging(spdlog::level::level_enum level, std::shared_ptr<StatusLine> status) {
  auto inner = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto sink = std::make_shared<ConsoleSink>(inner, std::move(status));
  auto logger = std::make_shared<spdlog::logger>("hoverlinkd", sink);
  const bool journal = environment_variable("JOURNAL_STREAM").has_value();
  logger->set_pattern(journal ? "%^%l%$: %v" : "%H:%M:%S.%e %^%-5l%$ %v");
  logger->set_level(level);
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
}

}  // namespace hoverlink::app
