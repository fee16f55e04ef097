# core/service: synthesis as a service (thesis §3.6) -- a bounded job queue over read-only talking
# heads (SynthService) and `thead serve`'s HTTP/1.1 front (HttpServer, on Boost.Beast: it lets the
# server watch each connection's socket, so a client that leaves cancels its job, which Debian 12's
# cpp-httplib 0.11 cannot tell a handler), with its web page.
thead_embed_text(serve_index_cpp kServeIndexHtml ${THEAD_RESOURCE_DIR}/web/serve.html)
thead_core_library(service
  SOURCES src/SynthService.cpp src/HttpServer.cpp ${serve_index_cpp}
  PUBLIC_DEPS thead::base thead::player
  PRIVATE_DEPS Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
