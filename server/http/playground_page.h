// The playground page (server/playground/index.html): one self-contained HTML
// page, inline CSS and JavaScript and no external resources, that drives the
// HTTP/JSON API from a browser (pick an action, generate, watch, download).
// Its bytes are built into the binary: server/playground/embed_page.cmake
// writes them into a generated source at build time.
//
// Who may call it: the HTTP server, to answer GET /. Immutable data;
// thread-safe.
#ifndef MUGL_SERVER_HTTP_PLAYGROUND_PAGE_H_
#define MUGL_SERVER_HTTP_PLAYGROUND_PAGE_H_

#include "absl/strings/string_view.h"

namespace mugl::server {

// The page's bytes, exactly as in server/playground/index.html (UTF-8,
// text/html). Valid for the life of the program.
absl::string_view PlaygroundPage();

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_PLAYGROUND_PAGE_H_
