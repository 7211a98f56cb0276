// Client for OpenAI-compatible chat-completions servers (vLLM, Ollama, llama.cpp server, hosted
// APIs). Images go inline as base64 data URLs. cpp-httplib stays inside this file.
#include <chrono>
#include <thread>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/text.hpp"
#include "tasc/vlm/providers_internal.hpp"

#include <spdlog/spdlog.h>

// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace tasc {

void cache_reply(const std::filesystem::path& scene_folder, const std::filesystem::path& stem,
                 const std::string& text) {
  auto path = scene_folder / stem;
  path += ".txt";
  write_file_atomically(path, text);
}

namespace {

struct Endpoint {
  std::string scheme_host_port;  // "http://127.0.0.1:8000"
  std::string path;              // "/v1/chat/completions"
};

Endpoint parse_base_url(const std::string& url) {
  const auto scheme_end = url.find("://");
  if (scheme_end == std::string::npos ||
      (url.compare(0, scheme_end, "http") != 0 && url.compare(0, scheme_end, "https") != 0)) {
    throw UsageError("--vlm-base-url",
                     "expected http://host[:port][/path] or https://..., got '" + url + "'");
  }
  const auto path_start = url.find('/', scheme_end + 3);
  Endpoint e;
  e.scheme_host_port = url.substr(0, path_start);
  std::string prefix = path_start == std::string::npos ? "" : url.substr(path_start);
  while (!prefix.empty() && prefix.back() == '/') prefix.pop_back();
  e.path = prefix + "/chat/completions";
  return e;
}

class OpenAiProvider final : public VlmProvider {
 public:
  explicit OpenAiProvider(OpenAiOptions o)
      : options_(std::move(o)), endpoint_(parse_base_url(options_.base_url)) {
    if (!(options_.timeout_s > 0.0)) throw UsageError("--vlm-timeout", "must be positive");
    if (options_.retries < 0) throw UsageError("--vlm-retries", "must be >= 0");
    if (options_.max_reply_bytes == 0) throw UsageError("max_reply_bytes", "must be positive");
  }
  VlmKind kind() const override { return VlmKind::kOpenai; }

  VlmSceneReply query_scene(const SceneQuery& q) override {
    const std::string source = "openai reply (" + options_.model + ") for scene " + q.scene_id;
    const std::string text = complete(q.prompt, q.images, source);
    VlmSceneReply reply = parse_scene_reply(text, source);  // throws before anything is cached
    if (options_.cache_replies) cache_reply(q.scene_folder, recorded_scene_reply_stem(), text);
    return reply;
  }

  std::vector<AxisConstraint> query_constraints(const ConstraintQuery& q) override {
    const std::string source =
        "openai reply (" + options_.model + ") for " + q.actor_name + " -> " + q.target_name;
    const std::string text = complete(q.prompt, q.images, source);
    auto constraints = parse_constraint_reply(text, source);
    if (options_.cache_replies) {
      cache_reply(q.scene_folder, recorded_constraint_reply_stem(q.actor_name, q.target_name),
                  text);
    }
    return constraints;
  }

  PairReply query_pair(const ConstraintQuery& q) override {
    const std::string source = "openai reply (" + options_.model + ") to the pair query " +
                               q.actor_name + " -> " + q.target_name;
    const std::string text = complete(q.prompt, q.images, source);
    PairReply reply{"", parse_constraint_reply(text, source)};
    if (options_.cache_replies)
      cache_reply(q.scene_folder, recorded_pair_reply_stem(q.actor_name, q.target_name), text);
    return reply;
  }

 private:
  std::string request_body(const std::string& prompt, const std::vector<VlmImage>& images) const {
    Json content = Json::array();
    content.push_back({{"type", "text"}, {"text", prompt}});
    for (const auto& img : images) {
      content.push_back(
          {{"type", "image_url"},
           {"image_url", {{"url", "data:image/png;base64," + base64_encode(img.png_bytes)}}}});
    }
    Json body = {{"model", options_.model},
                 {"temperature", options_.temperature},
                 {"max_tokens", options_.max_tokens},
                 {"messages", Json::array({{{"role", "user"}, {"content", content}}})}};
    return body.dump();
  }

  // One completion, with retries on timeouts, connection errors, 429 and 5xx.
  std::string complete(const std::string& prompt, const std::vector<VlmImage>& images,
                       const std::string& source) {
    const std::string body = request_body(prompt, images);
    const auto secs = static_cast<time_t>(options_.timeout_s);
    const auto usecs = static_cast<time_t>((options_.timeout_s - static_cast<double>(secs)) * 1e6);
    double backoff = options_.retry_backoff_s;
    std::string last_error;
    for (int attempt = 0; attempt <= options_.retries; ++attempt) {
      if (attempt > 0) {
        spdlog::warn("vlm: {} (attempt {}/{}), retrying in {:.1f} s", last_error, attempt,
                     options_.retries + 1, backoff);
        std::this_thread::sleep_for(std::chrono::duration<double>(backoff));
        backoff *= 2.0;
      }
      httplib::Client client(endpoint_.scheme_host_port);
      client.set_connection_timeout(secs, usecs);
      client.set_read_timeout(secs, usecs);
      client.set_write_timeout(secs, usecs);
      httplib::Request req;
      req.method = "POST";
      req.path = endpoint_.path;
      req.body = body;
      req.headers.emplace("Content-Type", "application/json");
      if (!options_.api_key.empty())
        req.headers.emplace("Authorization", "Bearer " + options_.api_key);
      // The reply is read through a receiver so that its size is bounded while it streams in.
      std::string reply;
      bool too_large = false;
      req.content_receiver = [&](const char* data, std::size_t n, std::uint64_t, std::uint64_t) {
        if (reply.size() + n > options_.max_reply_bytes) {
          too_large = true;
          return false;
        }
        reply.append(data, n);
        return true;
      };
      const auto res = client.send(req);
      if (too_large) {
        throw InputError(source, "",
                         "server reply longer than " + std::to_string(options_.max_reply_bytes) +
                             " bytes (max_reply_bytes); not read further");
      }
      if (!res) {
        last_error =
            "request to " + options_.base_url + " failed: " + httplib::to_string(res.error());
        continue;
      }
      if (res->status == 429 || res->status >= 500) {
        last_error = "HTTP " + std::to_string(res->status) + " from " + options_.base_url;
        continue;
      }
      if (res->status != 200) {
        throw Error("vlm: HTTP " + std::to_string(res->status) + " from " + options_.base_url +
                    endpoint_.path + ": " + reply.substr(0, 200));
      }
      return extract_content(reply, source);
    }
    throw Error("vlm: " + last_error + " (gave up after " + std::to_string(options_.retries + 1) +
                " attempts)");
  }

  static std::string extract_content(const std::string& body, const std::string& source) {
    const Json j = Json::parse(body, nullptr, false);
    if (j.is_discarded() || !j.is_object())
      throw InputError(source, "", "server reply is not JSON");
    if (!j.contains("choices") || !j["choices"].is_array() || j["choices"].empty()) {
      throw InputError(source, "/choices", "missing in the server reply");
    }
    const Json& msg = j["choices"][0].contains("message") ? j["choices"][0]["message"] : Json();
    if (!msg.is_object() || !msg.contains("content") || !msg["content"].is_string()) {
      throw InputError(source, "/choices/0/message/content", "missing or not text");
    }
    return msg["content"].get<std::string>();
  }

  OpenAiOptions options_;
  Endpoint endpoint_;
};

}  // namespace

std::unique_ptr<VlmProvider> make_openai_provider(const OpenAiOptions& options) {
  return std::make_unique<OpenAiProvider>(options);
}

}  // namespace tasc
