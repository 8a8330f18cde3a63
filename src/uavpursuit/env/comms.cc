// The channel's configuration: reading, overriding, printing (the per-decision exchange is PursuitEnv's, in
// pursuit_env.cc, since it reads the env's state and observation blocks).
#include "uavpursuit/env/comms.h"

#include <cmath>
#include <optional>
#include <sstream>

#include "uavpursuit/common/error.h"
#include "uavpursuit/config/yaml_reader.h"

namespace uavpursuit::env {

int CommsConfig::MinLatency(double dt) const { return static_cast<int>(std::lround(latency_s.first / dt)); }
int CommsConfig::MaxLatency(double dt) const { return static_cast<int>(std::lround(latency_s.second / dt)); }

std::string CommsConfig::Describe() const {
  if (!enabled) return "perfect";
  std::ostringstream o;
  if (bursty) {
    o << "bursty loss (G-E p_gb " << config::Fmt(p_good_bad) << ", p_bg " << config::Fmt(p_bad_good) << ", loss "
      << config::Fmt(loss_good) << "/" << config::Fmt(loss_bad) << ")";
  } else {
    o << "loss " << config::Fmt(100 * loss) << " %";
  }
  o << ", latency ";
  if (latency_s.first == latency_s.second) {
    o << config::Fmt(latency_s.first) << " s";
  } else {
    o << config::Fmt(latency_s.first) << "-" << config::Fmt(latency_s.second) << " s";
  }
  o << ", range ";
  if (std::isfinite(range_m)) {
    o << config::Fmt(range_m) << " m";
  } else {
    o << "unlimited";
  }
  o << ", fallback " << (fallback == CommsFallback::kLast ? "last" : "none");
  if (fallback == CommsFallback::kLast) o << " (max age " << config::Fmt(max_age_s) << " s)";
  return o.str();
}

CommsConfig ReadCommsConfig(const config::MapReader& m, const CommsConfig& base) {
  CommsConfig c = base;
  c.enabled = true;
  c.loss = m.InRange("loss", 0, 1, c.loss);
  if (m.Has("burst")) {
    const config::MapReader b = m.Map("burst");
    c.bursty = true;
    c.p_good_bad = b.InRange("p_good_bad", 0, 1, c.p_good_bad);
    c.p_bad_good = b.InRange("p_bad_good", 0, 1, c.p_bad_good);
    c.loss_good = b.InRange("loss_good", 0, 1, c.loss_good);
    c.loss_bad = b.InRange("loss_bad", 0, 1, c.loss_bad);
    b.CheckNoUnknownKeys();
  }
  if (m.Has("loss") && m.Has("burst")) m.Fail("loss", "", "give either loss (i.i.d.) or burst (Gilbert-Elliott), not both");
  if (m.Has("loss")) c.bursty = false;
  if (m.Has("latency_s")) {
    const std::pair<double, double> r = m.Range("latency_s");
    if (!(r.first >= 0)) m.Fail("latency_s", r.first, "must be >= 0");
    if (r.second > 60) m.Fail("latency_s", r.second, "must be <= 60 s");
    c.latency_s = r;
  }
  if (m.Has("range_m")) {
    const double r = m.Double("range_m");
    if (!(r >= 0)) m.Fail("range_m", r, "must be >= 0 (.inf: unlimited)");
    c.range_m = r;
  }
  if (m.Has("fallback")) {
    c.fallback = m.Enum("fallback", {"last", "none"}) == "last" ? CommsFallback::kLast : CommsFallback::kNone;
  }
  if (m.Has("max_age_s")) {
    const double a = m.Double("max_age_s");
    if (!(a >= 0)) m.Fail("max_age_s", a, "must be >= 0 (.inf: keep forever)");
    c.max_age_s = a;
  }
  m.CheckNoUnknownKeys();
  return c;
}

CommsConfig ParseCommsOverride(const std::string& text, const CommsConfig& base, const std::string& label) {
  std::string doc = text;
  if (doc.compare(0, 3, "\xEF\xBB\xBF") == 0) doc.erase(0, 3);  // a UTF-8 byte-order mark (an editor's)
  std::string t = doc;
  // Leading blank and comment lines (a channel.yaml annotated by hand) are not the map.
  for (;;) {
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(t.begin());
    if (t.empty() || t.front() != '#') break;
    const size_t nl = t.find('\n');
    t.erase(0, nl == std::string::npos ? t.size() : nl + 1);
  }
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  if (t == "perfect") return CommsConfig{};
  if (t.empty()) throw InputError(label + ": comms: empty (give 'perfect' or a map such as 'loss: 0.2')");
  // The text itself as a YAML map (a flow map in braces, or a block map over lines, comments allowed), else a
  // flow map without its braces ("loss: 0.2, latency_s: [0, 0.5]", not a YAML document by itself).
  std::optional<config::MapReader> root;
  try {
    root.emplace(config::ParseYaml(doc, label).node(), label, "comms");  // as written: its line numbers
  } catch (const InputError&) {
    root.emplace(config::ParseYaml("{" + t + "}", label).node(), label, "comms");
  }
  const CommsConfig c = ReadCommsConfig(*root, base);
  root->CheckNoUnknownKeys();
  return c;
}

std::string CommsToYaml(const CommsConfig& c, bool exact) {
  if (!c.enabled) return "perfect";
  // Exact: channel.yaml and a checkpoint's channel are read back and compared (6 digits let a channel with
  // max_age_s 0.2499996 resume as 0.25).
  auto num = [exact](double v) {
    return std::isfinite(v) ? (exact ? config::FmtExact(v) : config::Fmt(v)) : std::string(".inf");
  };
  std::ostringstream o;
  o << "{";
  if (c.bursty) {
    o << "burst: {p_good_bad: " << num(c.p_good_bad) << ", p_bad_good: " << num(c.p_bad_good)
      << ", loss_good: " << num(c.loss_good) << ", loss_bad: " << num(c.loss_bad) << "}";
  } else {
    o << "loss: " << num(c.loss);
  }
  o << ", latency_s: [" << num(c.latency_s.first) << ", " << num(c.latency_s.second) << "]";
  o << ", range_m: " << num(c.range_m) << ", fallback: " << (c.fallback == CommsFallback::kLast ? "last" : "none")
    << ", max_age_s: " << num(c.max_age_s) << "}";
  return o.str();
}

const HeldMessage* CommState::Usable(const CommsConfig& cfg, double decision_interval_s, int receiver,
                                     int sender) const {
  const size_t link = static_cast<size_t>(receiver) * num_pursuers + sender;
  const HeldMessage& h = held[link];
  if (h.sent < 0) return nullptr;
  if (cfg.fallback == CommsFallback::kNone) return arrived_at[link] == now ? &h : nullptr;
  const double age_s = (now - h.sent) * decision_interval_s;
  return age_s <= cfg.max_age_s + 1e-9 ? &h : nullptr;
}

}  // namespace uavpursuit::env
