// Structured logging for the server: one line per event on stderr, as
// `ts=<RFC 3339 UTC> level=<info|warning|error> event=<name> key=value ...`,
// values quoted (with \" and \\ escaped) when they hold spaces, quotes, '='
// or control characters. Abseil 20220623 has no absl/log, hence this.
//
// Who may call it: any server code. Thread-safe: each line is written with a
// single write(2), so lines from different threads never interleave.
#ifndef MUGL_SERVER_OPS_LOG_H_
#define MUGL_SERVER_OPS_LOG_H_

#include <initializer_list>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

enum class LogLevel { kInfo, kWarning, kError };

// One key=value pair of a log line. Numbers are formatted with StrCat.
struct LogField {
  template <typename T>
  LogField(absl::string_view k, const T& v) : key(k), value(absl::StrCat(v)) {}
  LogField(absl::string_view k, absl::string_view v) : key(k), value(v) {}
  LogField(absl::string_view k, const std::string& v) : key(k), value(v) {}
  LogField(absl::string_view k, const char* v) : key(k), value(v) {}
  LogField(absl::string_view k, bool v) : key(k), value(v ? "true" : "false") {}

  absl::string_view key;
  std::string value;
};

// The line LogEvent writes, without the timestamp and newline (for tests).
std::string FormatLogFields(LogLevel level, absl::string_view event,
                            std::initializer_list<LogField> fields);

// Writes one event line to stderr.
void LogEvent(LogLevel level, absl::string_view event,
              std::initializer_list<LogField> fields = {});

// Silences LogEvent (for tests that exercise many error paths).
void SetLoggingEnabled(bool enabled);

}  // namespace mugl::server

#endif  // MUGL_SERVER_OPS_LOG_H_
