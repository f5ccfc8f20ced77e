// HTTP on one connection: the JSON endpoints, POST /v1/generate (on the offline pool, so I/O
// never waits for it), static files from the viewer folder, and the upgrade to /v1/stream
// after its parameters, token and the session limit are checked.
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "server/context.hpp"
#include "server/http_util.hpp"
#include "transgesture/error.hpp"

namespace transgesture::server {

namespace {

using Request = http::request<http::string_body>;

std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }
beast::string_view bsv(std::string_view s) { return {s.data(), s.size()}; }
using Response = http::response<http::string_body>;

std::shared_ptr<Response> reply(const Request& req, http::status st, std::string body, std::string_view type) {
  auto res = std::make_shared<Response>(st, req.version());
  res->set(http::field::server, "transgesture");
  res->set(http::field::content_type, bsv(type));
  res->keep_alive(req.keep_alive());
  res->body() = req.method() == http::verb::head ? std::string() : std::move(body);
  res->prepare_payload();
  if (req.method() == http::verb::head) res->content_length(body.size());
  return res;
}

std::shared_ptr<Response> error(const Request& req, http::status st, const std::string& what) {
  return reply(req, st, nlohmann::json{{"error", what}}.dump() + "\n", "application/json");
}

std::string stats_json(const Context& c) {
  const Stats& s = c.stats;
  const double up = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.started).count();
  const int64_t steps = s.steps_total;
  nlohmann::json j = {{"sessions_active", s.sessions_active.load()},
                      {"sessions_total", s.sessions_total.load()},
                      {"sessions_rejected_total", s.sessions_rejected_total.load()},
                      {"frames_sent_total", s.frames_sent_total.load()},
                      {"frames_generated_total", s.frames_generated_total.load()},
                      {"bytes_sent_total", s.bytes_sent_total.load()},
                      {"slow_closes_total", s.slow_closes_total.load()},
                      {"protocol_errors_total", s.protocol_errors_total.load()},
                      {"generate_requests_total", s.generate_requests_total.load()},
                      {"vmc_sessions_total", s.vmc_sessions_total.load()},
                      {"vmc_refused_total", s.vmc_refused_total.load()},
                      {"vmc_bundles_total", s.vmc_bundles_total.load()},
                      {"vmc_dropped_total", s.vmc_dropped_total.load()},
                      {"http_requests_total", s.http_requests_total.load()},
                      {"batched_steps_total", steps},
                      {"mean_batch", steps ? double(s.stream_steps_total) / double(steps) : 0.0},
                      {"max_sessions", c.opt.max_sessions},
                      {"compute_threads", c.opt.threads},
                      {"draining", c.draining.load()},
                      {"uptime_seconds", up}};
  return j.dump() + "\n";
}

// The token from "Authorization: Bearer T" or ?token=T.
bool authorised(const Context& c, const Request& req, const Target& t) {
  if (c.opt.token.empty()) return true;
  const std::string_view auth = sv(req[http::field::authorization]);
  if (auth.starts_with("Bearer ") && same_token(auth.substr(7), c.opt.token)) return true;
  const auto q = t.query.find("token");
  return q != t.query.end() && same_token(q->second, c.opt.token);
}

// ?lookahead=K: 0..max, or the generator's default when absent.
std::optional<StreamOptions> lookahead_of(const Context& c, const Target& t, std::string& why) {
  StreamOptions so;
  const auto it = t.query.find("lookahead");
  if (it == t.query.end()) return so;
  const int max = c.gen.SmoothingLookahead();
  const auto k = parse_int(it->second, 0, max);
  if (!k) {
    why = "lookahead must be an integer in 0.." + std::to_string(max) + ", got '" + it->second + "'";
    return std::nullopt;
  }
  so.lookahead = int(*k);
  return so;
}

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Context& ctx, tcp::socket&& s) : ctx_(ctx), stream_(std::move(s)) {}
  void Start() { do_read(); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(ctx_.opt.max_upload);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buf_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, size_t) {
    if (ec == http::error::end_of_stream) return shutdown();
    if (ec == http::error::body_limit) {
      Request r;
      r.version(11);
      r.keep_alive(false);
      return send(error(r, http::status::payload_too_large,
                        "body over " + std::to_string(ctx_.opt.max_upload) + " bytes (--max-upload)"));
    }
    if (ec) return shutdown();
    ++ctx_.stats.http_requests_total;
    Request req = parser_->release();
    const auto t = parse_target(sv(req.target()));
    if (!t) return send(error(req, http::status::bad_request, "malformed request target"));
    if (websocket::is_upgrade(req)) return upgrade(std::move(req), *t);
    route(req, *t);
  }

  void route(const Request& req, const Target& t) {
    const bool get = req.method() == http::verb::get || req.method() == http::verb::head;
    const std::string& p = t.path;
    if (p == "/healthz") return send(reply(req, http::status::ok, "ok\n", "text/plain; charset=utf-8"));
    if (p.starts_with("/v1/")) {
      if (!authorised(ctx_, req, t)) {
        auto res = error(req, http::status::unauthorized, "missing or wrong token");
        res->set(http::field::www_authenticate, "Bearer");
        return send(res);
      }
      if (p == "/v1/generate") {
        if (req.method() != http::verb::post) return send(error(req, http::status::method_not_allowed, "use POST"));
        return generate(req, t);
      }
      if (!get) return send(error(req, http::status::method_not_allowed, "use GET"));
      if (p == "/v1/info") return send(reply(req, http::status::ok, ctx_.info_json, "application/json"));
      if (p == "/v1/stats") return send(reply(req, http::status::ok, stats_json(ctx_), "application/json"));
      if (p == "/v1/skeleton.bvh") return send(reply(req, http::status::ok, ctx_.skeleton_bvh, mime_type("x.bvh")));
      if (p == "/v1/stream") return send(error(req, http::status::upgrade_required, "/v1/stream is a WebSocket"));
      return send(error(req, http::status::not_found, "no such endpoint: " + p));
    }
    if (!get) return send(error(req, http::status::method_not_allowed, "static files: use GET"));
    static_file(req, p);
  }

  void static_file(const Request& req, const std::string& p) {
    if (ctx_.viewer.empty()) return send(error(req, http::status::not_found, "no viewer folder"));
    std::filesystem::path file;
    switch (resolve_static(ctx_.viewer, p, file)) {
      case StaticStatus::bad_request: return send(error(req, http::status::bad_request, "bad path"));
      case StaticStatus::forbidden: return send(error(req, http::status::forbidden, "outside the viewer folder"));
      case StaticStatus::not_found: return send(error(req, http::status::not_found, "not found: " + p));
      case StaticStatus::ok: break;
    }
    std::ifstream in(file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    if (!in && !in.eof()) return send(error(req, http::status::internal_server_error, "cannot read file"));
    auto res = reply(req, http::status::ok, body.str(), mime_type(file));
    res->set(http::field::cache_control, "no-cache");
    send(res);
  }

  // WAV body -> BVH, on the offline pool; the reply is posted back to this connection.
  void generate(const Request& req, const Target& t) {
    std::string why;
    const auto so = lookahead_of(ctx_, t, why);
    if (!so) return send(error(req, http::status::bad_request, why));
    ++ctx_.stats.generate_requests_total;
    ++ctx_.generate_active;
    auto self = shared_from_this();
    auto request = std::make_shared<Request>(req);
    asio::post(*ctx_.offline, [self, request, so = *so] {
      std::shared_ptr<Response> res;
      try {
        const Audio audio = decode_audio(request->body(), "request body");
        const Generated g = transgesture::generate(self->ctx_.gen, audio, "request body", so);
        const Motion out = output_motion(self->ctx_.gen, g.motion);
        res = reply(*request, http::status::ok, format_bvh(out), mime_type("x.bvh"));
      } catch (const Error& e) {
        res = error(*request, http::status::unprocessable_entity, e.what());
      } catch (const std::exception& e) {
        res = error(*request, http::status::internal_server_error, e.what());
      }
      asio::post(self->stream_.get_executor(), [self, res] {
        --self->ctx_.generate_active;
        self->send(res);
      });
    });
  }

  void upgrade(Request&& req, const Target& t) {
    if (t.path != "/v1/stream") return send(error(req, http::status::not_found, "WebSocket endpoint is /v1/stream"));
    if (!authorised(ctx_, req, t)) return send(error(req, http::status::unauthorized, "missing or wrong token"));
    if (ctx_.draining) return send(error(req, http::status::service_unavailable, "server shutting down"));
    const auto rate_it = t.query.find("rate");
    if (rate_it == t.query.end()) return send(error(req, http::status::bad_request, "missing rate (e.g. ?rate=16000)"));
    const auto rate = parse_int(rate_it->second, 1000, 384000);
    if (!rate)
      return send(error(req, http::status::bad_request, "rate must be an integer in 1000..384000, got '" + rate_it->second + "'"));
    const auto fmt = t.query.count("format") ? t.query.at("format") : std::string("json");
    if (fmt != "json" && fmt != "f32")
      return send(error(req, http::status::bad_request, "format must be json or f32, got '" + fmt + "'"));
    std::string why;
    const auto so = lookahead_of(ctx_, t, why);
    if (!so) return send(error(req, http::status::bad_request, why));
    std::unique_ptr<VmcSender> vmc;
    if (const auto v = t.query.find("vmc"); v != t.query.end()) {
      http::status st = http::status::ok;
      vmc = vmc_sender(v->second, st, why);
      if (!vmc) {
        ++ctx_.stats.vmc_refused_total;
        return send(error(req, st, why));
      }
    }
    if (++ctx_.stats.sessions_active > ctx_.opt.max_sessions) {
      --ctx_.stats.sessions_active;
      ++ctx_.stats.sessions_rejected_total;
      auto res = error(req, http::status::service_unavailable,
                       "session limit reached (" + std::to_string(ctx_.opt.max_sessions) + ")");
      res->set(http::field::retry_after, "1");
      return send(res);
    }
    ++ctx_.stats.sessions_total;
    if (vmc) ++ctx_.stats.vmc_sessions_total;
    std::string early(static_cast<const char*>(buf_.data().data()), buf_.size());
    start_ws_session(ctx_, std::move(stream_), std::move(req), std::move(early), *so, int(*rate), fmt == "f32",
                     std::move(vmc));
  }

  // ?vmc=HOST[:PORT]: a sender when the allow-list admits it; else null, the status and why.
  std::unique_ptr<VmcSender> vmc_sender(const std::string& spec, http::status& st, std::string& why) {
    st = http::status::forbidden;
    if (ctx_.vmc_allow.Empty()) return why = "VMC is disabled on this server (serve --vmc-allow)", nullptr;
    const auto target = parse_vmc_target(spec, why);
    if (!target) return st = http::status::bad_request, nullptr;
    if (!ctx_.vmc_allow.Allows(target->address, target->endpoint.port))
      return why = "VMC target '" + spec + "' is not in this server's --vmc-allow list", nullptr;
    try {
      return std::make_unique<VmcSender>(target->endpoint, ctx_.gen.GetSkeleton(), nullptr, *ctx_.vmc_map, true);
    } catch (const Error& e) {
      st = http::status::internal_server_error;
      why = e.what();
      return nullptr;
    }
  }

  void send(std::shared_ptr<Response> res) {
    stream_.expires_after(std::chrono::seconds(30));
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, size_t) {
      if (ec || !res->keep_alive()) return self->shutdown();
      self->do_read();
    });
  }

  void shutdown() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  Context& ctx_;
  beast::tcp_stream stream_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void start_http_session(Context& ctx, tcp::socket&& socket) {
  std::make_shared<HttpSession>(ctx, std::move(socket))->Start();
}

}  // namespace transgesture::server
