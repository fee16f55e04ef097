#pragma once
// One HTTP/1.1 request and its reply over a blocking socket (Boost.Beast): the newscaster's feed
// from a URL on this machine, the help-desk client's request to its server.
#include <cstddef>
#include <map>
#include <string>

namespace thead::core {

/// http://HOST[:PORT][/PATH], HOST a name, an IPv4 address or [IPv6].
struct HttpUrl {
  std::string host;  ///< without brackets
  std::string port = "80";
  std::string hostPort;  ///< as written, for the Host header
  std::string target = "/";
};

/// Throws DataError for a URL that is not http://HOST[:PORT][/PATH].
HttpUrl parseHttpUrl(const std::string& url);

struct HttpExchange {
  int status = 0;
  std::string contentType, body;
  double seconds = 0;  ///< request written to last byte read
};

/// Sends method (GET or POST) with body and headers, reads the reply (a body past bodyLimit bytes
/// fails). Throws IoError "failure: REASON" when the server cannot be reached or the reply read.
HttpExchange httpExchange(const HttpUrl& url, const std::string& method, const std::string& body,
                          const std::map<std::string, std::string>& headers, size_t bodyLimit,
                          const std::string& failure);

}  // namespace thead::core
