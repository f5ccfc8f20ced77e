// The Boost.Beast names the server (and its test clients, through `using namespace net`) use.
#pragma once
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp uses std::exchange unincluded

#include <boost/asio.hpp>
#include <boost/beast.hpp>

namespace transgesture::net {
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
}  // namespace transgesture::net

namespace transgesture::server {
using namespace net;
}  // namespace transgesture::server
