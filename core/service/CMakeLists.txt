# core/service: the applications of thesis §3.6 -- synthesis as a service (SynthService: a bounded
# job queue over read-only talking heads; HttpServer: `thead serve`'s HTTP/1.1 front, on Boost.Beast,
# which lets the server watch each connection's socket so that a client that leaves cancels its job,
# which Debian 12's cpp-httplib 0.11 cannot tell a handler) with its web page, and the automated
# newscaster (Feed: RSS and Atom through libxml2; Newscast: the site with captions, SMIL and HLS).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
thead_embed_text(serve_index_cpp kServeIndexHtml ${THEAD_RESOURCE_DIR}/web/serve.html)
thead_embed_text(newscast_index_cpp kNewscastIndexHtml ${THEAD_RESOURCE_DIR}/web/newscast.html)
thead_core_library(service
  SOURCES src/SynthService.cpp src/HttpServer.cpp src/Feed.cpp src/Captions.cpp src/Newscast.cpp src/HelpDesk.cpp src/Base64.cpp src/HttpFetch.cpp
          ${serve_index_cpp} ${newscast_index_cpp}
  PUBLIC_DEPS thead::base thead::player thead::labels
  PRIVATE_DEPS thead::media Boost::headers PkgConfig::LIBXML2 nlohmann_json::nlohmann_json Threads::Threads)
