// An HTTP request as the HTTP API's handlers see it (method, path, decoded
// query parameters, headers by case-insensitive name, body, peer) and the
// response they give (status, content type, headers, body): plain values,
// independent of the HTTP library underneath (http_server.h).
//
// Who may call it: the HTTP server and the HTTP API. Value types:
// thread-compatible.
#ifndef MUGL_SERVER_HTTP_HTTP_MESSAGE_H_
#define MUGL_SERVER_HTTP_HTTP_MESSAGE_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/strings/string_view.h"

namespace mugl::server {

struct HttpRequest {
  std::string method;
  std::string target;  // as sent: path and query
  std::string path;    // the target before '?'
  // The query's name=value pairs, percent-decoded ('+' is a space), in order.
  std::vector<std::pair<std::string, std::string>> query;
  // Header fields as received.
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
  std::string peer;  // "ip:port"

  bool has_param(absl::string_view name) const;
  // The first value of query parameter `name`; empty if absent.
  std::string param(absl::string_view name) const;
  bool has_header(absl::string_view name) const;
  // The first value of header `name` (case-insensitive); empty if absent.
  std::string header(absl::string_view name) const;
};

struct HttpResponse {
  int status = 200;
  std::string content_type;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;

  void set_header(std::string name, std::string value) {
    headers.emplace_back(std::move(name), std::move(value));
  }
};

// The query string's pairs ("a=1&b=x%20y" -> {a,1},{b,"x y"}); a malformed
// escape is kept as it is.
std::vector<std::pair<std::string, std::string>> ParseQuery(
    absl::string_view query);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_MESSAGE_H_
