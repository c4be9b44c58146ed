# The HTTP edge: an event-driven HTTP/1.1 server on Boost.Beast (Debian's
# header-only libboost-dev) with TLS through Asio's OpenSSL stream, the
# HTTP/JSON API over the core, /metrics, and the playground page.

# GET /'s page, embedded at build time: defines ${MUGL_PLAYGROUND_PAGE_CC}.
include(playground/playground_page.cmake)

add_library(mugl_server_http STATIC
  http_api.cc              # the routes
  http_export.cc           # POST /v1/motions:export
  http_timeline.cc         # POST /v1/timelines:generate
  http_generate_stream.cc  # one Generate call's HTTP transport
  http_json.cc             # protobuf JSON for HTTP bodies
  http_message.cc          # requests and responses as plain values
  http_motion_framing.cc   # NDJSON, SSE and binary motion frames
  http_request.cc          # reading request bodies, error responses
  http_server.cc           # connections, limits, timeouts (Beast)
  http_status.cc           # status codes -> the error JSON
  metrics_endpoint.cc      # GET /metrics
  ${MUGL_PLAYGROUND_PAGE_CC}  # GET /: the playground page (generated)
)
target_include_directories(mugl_server_http PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_http)
target_link_libraries(mugl_server_http PUBLIC
  mugl_server_core mugl_export mugl_proto Boost::headers OpenSSL::SSL
  OpenSSL::Crypto nlohmann_json::nlohmann_json prometheus-cpp::core
  Threads::Threads)
# Asio's own headers only (no Boost.System library to link).
target_compile_definitions(mugl_server_http PUBLIC BOOST_ERROR_CODE_HEADER_ONLY)
