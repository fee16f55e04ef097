#include "HttpFetch.h"

#include <chrono>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "thead/base/Error.h"

namespace thead::core {

HttpUrl parseHttpUrl(const std::string& url) {
  if (url.rfind("http://", 0) != 0) throw DataError("not an http:// URL: " + url);
  HttpUrl u;
  const std::string rest = url.substr(7);
  const size_t slash = rest.find('/');
  u.hostPort = rest.substr(0, slash);
  if (slash != std::string::npos) u.target = rest.substr(slash);
  u.host = u.hostPort;
  if (!u.hostPort.empty() && u.hostPort[0] == '[') {
    u.host = u.hostPort.substr(1, u.hostPort.find(']') - 1);
    const size_t colon = u.hostPort.find("]:");
    if (colon != std::string::npos) u.port = u.hostPort.substr(colon + 2);
  } else if (const size_t colon = u.hostPort.rfind(':'); colon != std::string::npos) {
    u.host = u.hostPort.substr(0, colon);
    u.port = u.hostPort.substr(colon + 1);
  }
  if (u.host.empty()) throw DataError("an http:// URL without a host: " + url);
  return u;
}

HttpExchange httpExchange(const HttpUrl& url, const std::string& method, const std::string& body,
                          const std::map<std::string, std::string>& headers, size_t bodyLimit,
                          const std::string& failure) {
  namespace http = boost::beast::http;
  HttpExchange out;
  try {
    boost::asio::io_context ioc;
    boost::asio::ip::tcp::resolver resolver(ioc);
    boost::asio::ip::tcp::socket socket(ioc);
    boost::asio::connect(socket, resolver.resolve(url.host == "localhost" ? "127.0.0.1" : url.host, url.port));
    http::request<http::string_body> rq{http::string_to_verb(method), url.target, 11};
    rq.set(http::field::host, url.hostPort);
    for (const auto& [name, value] : headers) rq.set(name, value);
    rq.body() = body;
    rq.prepare_payload();
    const auto t0 = std::chrono::steady_clock::now();
    http::write(socket, rq);
    boost::beast::flat_buffer buffer;
    http::response_parser<http::string_body> parser;
    parser.body_limit(bodyLimit);
    http::read(socket, buffer, parser);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.status = parser.get().result_int();
    out.body = parser.get().body();
    if (auto ct = parser.get().find(http::field::content_type); ct != parser.get().end())
      out.contentType = std::string(ct->value());
  } catch (const boost::system::system_error& e) {
    throw IoError(failure + ": " + e.code().message());
  }
  return out;
}

}  // namespace thead::core
