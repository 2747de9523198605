// MAJA-DDPG with libtorch (maja_ddpg.hpp).
#include "maja_ddpg.hpp"

#include <torch/torch.h>

#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "util/output_file.hpp"

namespace intman::training {
namespace {

// The actor: logits [B, N_r] from joint states [B, N_r * 10].
struct ActorImpl : torch::nn::Module {
  ActorImpl(LearnedPolicyKind kind, int n_r, int hidden) : kind_(kind), n_r_(n_r) {
    if (kind == LearnedPolicyKind::kShared) {
      // Remark 7: 10 -> 4 (ReLU) -> 2 (linear) -> 1, the same for every robot.
      net = torch::nn::Sequential(torch::nn::Linear(kFeatureCount, 4), torch::nn::ReLU(),
                                  torch::nn::Linear(4, 2), torch::nn::Linear(2, 1));
    } else {
      net = torch::nn::Sequential(torch::nn::Linear(n_r * kFeatureCount, hidden), torch::nn::ReLU(),
                                  torch::nn::Linear(hidden, hidden), torch::nn::ReLU(),
                                  torch::nn::Linear(hidden, n_r));
    }
    register_module("net", net);
  }
  torch::Tensor forward(const torch::Tensor& state) {
    const long b = state.size(0);
    if (kind_ == LearnedPolicyKind::kShared)
      return net->forward(state.view({b, n_r_, kFeatureCount})).view({b, n_r_});
    return net->forward(state);
  }
  LearnedPolicyKind kind_;
  int n_r_;
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(Actor);

// The central critic Q(s, a): a state branch (256, 64), an action branch (64),
// then 256 - 256 - 1 (the layer sizes of the paper's code, without its batch
// normalization).
struct MlpCriticImpl : torch::nn::Module {
  explicit MlpCriticImpl(int n_r) {
    s1 = register_module("s1", torch::nn::Linear(n_r * kFeatureCount, 256));
    s2 = register_module("s2", torch::nn::Linear(256, 64));
    a1 = register_module("a1", torch::nn::Linear(n_r, 64));
    h1 = register_module("h1", torch::nn::Linear(128, 256));
    h2 = register_module("h2", torch::nn::Linear(256, 256));
    out = register_module("out", torch::nn::Linear(256, 1));
  }
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& a) {
    const torch::Tensor xs = torch::relu(s2(torch::relu(s1(s))));
    const torch::Tensor xa = torch::relu(a1(a));
    const torch::Tensor h = torch::relu(h2(torch::relu(h1(torch::cat({xs, xa}, 1)))));
    return out(h).squeeze(1);
  }
  torch::nn::Linear s1{nullptr}, s2{nullptr}, a1{nullptr}, h1{nullptr}, h2{nullptr}, out{nullptr};
};
TORCH_MODULE(MlpCritic);

// A central critic that is a function of the set of robots: each robot's
// features with its own index through a shared encoder φ, summed over the
// real robots (pseudo robots, f_0 = -1, are left out), then ρ. It is still
// Q(s, a) of the joint state and the joint action, but the same whichever
// slots the robots of V_p happen to occupy, so it learns from far fewer
// tuples than the MLP critic.
struct SetCriticImpl : torch::nn::Module {
  explicit SetCriticImpl(int n_r) : n_r_(n_r) {
    phi1 = register_module("phi1", torch::nn::Linear(kFeatureCount + 1, 64));
    phi2 = register_module("phi2", torch::nn::Linear(64, 64));
    rho1 = register_module("rho1", torch::nn::Linear(64, 64));
    out = register_module("out", torch::nn::Linear(64, 1));
  }
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& a) {
    const long b = s.size(0);
    const torch::Tensor f = s.view({b, n_r_, kFeatureCount});
    const torch::Tensor real = (f.select(2, 0) > -0.5).to(torch::kFloat32).unsqueeze(2);
    const torch::Tensor x = torch::cat({f, a.unsqueeze(2)}, 2);
    const torch::Tensor e = torch::relu(phi2(torch::relu(phi1(x)))) * real;
    return out(torch::relu(rho1(e.sum(1)))).squeeze(1);
  }
  int n_r_;
  torch::nn::Linear phi1{nullptr}, phi2{nullptr}, rho1{nullptr}, out{nullptr};
};
TORCH_MODULE(SetCritic);

// The critic of the configuration's kind.
struct CriticImpl : torch::nn::Module {
  CriticImpl(int n_r, CriticKind kind) {
    if (kind == CriticKind::kSet)
      set = register_module("set", SetCritic(n_r));
    else
      mlp = register_module("mlp", MlpCritic(n_r));
  }
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& a) {
    return set ? set->forward(s, a) : mlp->forward(s, a);
  }
  SetCritic set{nullptr};
  MlpCritic mlp{nullptr};
};
TORCH_MODULE(Critic);

// Softmax over the masked-in entries of each row; 0 elsewhere (a row with no
// real robot, a final state, is all 0).
torch::Tensor MaskedSoftmax(const torch::Tensor& logits, const torch::Tensor& mask) {
  const torch::Tensor l = logits.masked_fill(mask.logical_not(), -1e30);
  const torch::Tensor m = std::get<0>(l.max(1, true));
  const torch::Tensor e = (l - m).exp() * mask.to(torch::kFloat32);
  return e / e.sum(1, true).clamp_min(1e-30);
}

torch::Tensor MaskOf(const torch::Tensor& n_real, int n_r) {
  return torch::arange(n_r, torch::kInt64).unsqueeze(0) < n_real.unsqueeze(1);
}

// A joint state as a batch of one (no copy: valid while `state` lives).
torch::Tensor BatchOfOne(const std::vector<float>& state) {
  return torch::from_blob(const_cast<float*>(state.data()), {1, static_cast<long>(state.size())},
                          torch::kFloat32);
}

void CopyParameters(torch::nn::Module& to, const torch::nn::Module& from) {
  torch::NoGradGuard no_grad;
  auto t = to.parameters();
  auto f = from.parameters();
  for (size_t i = 0; i < t.size(); ++i) t[i].copy_(f[i]);
}

void Polyak(torch::nn::Module& target, const torch::nn::Module& net, double tau) {
  torch::NoGradGuard no_grad;
  auto t = target.parameters();
  auto f = net.parameters();
  for (size_t i = 0; i < t.size(); ++i) t[i].mul_(1.0 - tau).add_(f[i], tau);
}

// What a checkpoint belongs to: the learner's settings and the number of
// tuples it learns from, as "key=value" pairs. A checkpoint of another
// learning (another seed, kind or buffer) is refused rather than resumed.
std::vector<std::pair<std::string, std::string>> LearningIdentity(const DdpgConfig& c,
                                                                  long tuples) {
  auto num = [](double v) {
    std::ostringstream o;
    o.precision(17);
    o << v;
    return o.str();
  };
  return {{"kind", c.kind == LearnedPolicyKind::kShared ? "shared" : "central"},
          {"critic", c.critic == CriticKind::kSet ? "set" : "mlp"},
          {"N_r", std::to_string(c.n_r)},
          {"seed", std::to_string(c.seed)},
          {"batch", std::to_string(c.batch)},
          {"actor_lr", num(c.actor_lr)},
          {"critic_lr", num(c.critic_lr)},
          {"polyak", num(c.polyak)},
          {"gamma", num(c.gamma)},
          {"reward_scale", num(c.reward_scale)},
          {"central_hidden", std::to_string(c.central_hidden)},
          {"tuples", std::to_string(tuples)}};
}

std::string IdentityText(const std::vector<std::pair<std::string, std::string>>& id) {
  std::string text = ";";
  for (const auto& [key, value] : id) text += key + "=" + value + ";";
  return text;
}

torch::Tensor BytesTensor(std::string text) {
  return torch::from_blob(text.data(), {static_cast<long>(text.size())}, torch::kUInt8).clone();
}

std::string TensorBytes(const torch::Tensor& t) {
  return {reinterpret_cast<const char*>(t.data_ptr<uint8_t>()), static_cast<size_t>(t.numel())};
}

}  // namespace

struct MajaDdpg::Impl {
  Impl(const DdpgConfig& c)
      : actor(c.kind, c.n_r, c.central_hidden),
        target_actor(c.kind, c.n_r, c.central_hidden),
        critic(c.n_r, c.critic),
        target_critic(c.n_r, c.critic),
        actor_opt(actor->parameters(), torch::optim::AdamOptions(c.actor_lr)),
        critic_opt(critic->parameters(), torch::optim::AdamOptions(c.critic_lr)),
        draws(c.seed ^ 0x9e3779b97f4a7c15ULL) {}
  Actor actor, target_actor;
  Critic critic, target_critic;
  torch::optim::Adam actor_opt, critic_opt;
  std::mt19937_64 draws;
  long iterations = 0;
  // The data, as tensors.
  torch::Tensor s, a, r, s2, n, n2, done;
};

MajaDdpg::MajaDdpg(DdpgConfig config) : config_(config) {
  if (config_.n_r < 1) throw std::invalid_argument("MAJA-DDPG: N_r must be >= 1");
  // One thread: the same seed gives the same networks bit for bit.
  torch::set_num_threads(1);
  torch::manual_seed(config_.seed);
  impl_ = std::make_unique<Impl>(config_);
  CopyParameters(*impl_->target_actor, *impl_->actor);
  CopyParameters(*impl_->target_critic, *impl_->critic);
}

MajaDdpg::~MajaDdpg() = default;

long MajaDdpg::iterations() const { return impl_->iterations; }

std::vector<float> MajaDdpg::Act(const std::vector<float>& state, int n_real) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor s = BatchOfOne(state);
  const torch::Tensor mask = MaskOf(torch::full({1}, n_real, torch::kInt64), config_.n_r);
  const torch::Tensor a = MaskedSoftmax(impl_->actor->forward(s), mask).contiguous();
  return {a.data_ptr<float>(), a.data_ptr<float>() + config_.n_r};
}

std::vector<double> MajaDdpg::RawIndices(const std::vector<float>& state, int n_real) const {
  torch::NoGradGuard no_grad;
  const torch::Tensor s = BatchOfOne(state);
  const torch::Tensor p = impl_->actor->forward(s).contiguous();
  return {p.data_ptr<float>(), p.data_ptr<float>() + n_real};
}

void MajaDdpg::SetData(const std::vector<Transition>& tr) {
  const long m = static_cast<long>(tr.size());
  const long w = static_cast<long>(config_.n_r) * kFeatureCount;
  Impl& d = *impl_;
  d.s = torch::empty({m, w});
  d.s2 = torch::empty({m, w});
  d.a = torch::empty({m, config_.n_r});
  d.r = torch::empty({m});
  d.n = torch::empty({m}, torch::kInt64);
  d.n2 = torch::empty({m}, torch::kInt64);
  d.done = torch::empty({m});
  float* s = d.s.data_ptr<float>();
  float* s2 = d.s2.data_ptr<float>();
  float* a = d.a.data_ptr<float>();
  float* r = d.r.data_ptr<float>();
  float* done = d.done.data_ptr<float>();
  int64_t* n = d.n.data_ptr<int64_t>();
  int64_t* n2 = d.n2.data_ptr<int64_t>();
  for (long i = 0; i < m; ++i) {
    const Transition& t = tr[static_cast<size_t>(i)];
    if (static_cast<long>(t.state.size()) != w || static_cast<long>(t.next_state.size()) != w ||
        static_cast<int>(t.action.size()) != config_.n_r)
      throw std::invalid_argument("MAJA-DDPG: a tuple of another N_r than the learner's");
    std::copy(t.state.begin(), t.state.end(), s + i * w);
    std::copy(t.next_state.begin(), t.next_state.end(), s2 + i * w);
    std::copy(t.action.begin(), t.action.end(), a + i * config_.n_r);
    r[i] = t.reward;
    n[i] = t.n_real;
    n2[i] = t.n_real_next;
    done[i] = t.done ? 1.0f : 0.0f;
  }
}

UpdateStats MajaDdpg::Update() {
  Impl& d = *impl_;
  const long m = d.s.defined() ? d.s.size(0) : 0;
  if (m == 0) throw std::logic_error("MAJA-DDPG: no data to learn from");
  std::vector<int64_t> pick(static_cast<size_t>(config_.batch));
  std::uniform_int_distribution<int64_t> u(0, m - 1);
  for (int64_t& i : pick) i = u(d.draws);
  const torch::Tensor idx = torch::tensor(pick, torch::kInt64);
  const torch::Tensor s = d.s.index_select(0, idx), s2 = d.s2.index_select(0, idx),
                      a = d.a.index_select(0, idx),
                      r = d.r.index_select(0, idx) * config_.reward_scale,
                      done = d.done.index_select(0, idx);
  const torch::Tensor mask = MaskOf(d.n.index_select(0, idx), config_.n_r);
  const torch::Tensor mask2 = MaskOf(d.n2.index_select(0, idx), config_.n_r);

  // (15): the critic towards R + γ Q̂(s', Ĝ(s')).
  torch::Tensor y;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor a2 = MaskedSoftmax(d.target_actor->forward(s2), mask2);
    y = r + config_.gamma * (1 - done) * d.target_critic->forward(s2, a2);
  }
  d.critic_opt.zero_grad();
  const torch::Tensor critic_loss = torch::mse_loss(d.critic->forward(s, a), y);
  critic_loss.backward();
  d.critic_opt.step();

  // (16): the shared actor up the critic's gradient through the joint action.
  d.actor_opt.zero_grad();
  const torch::Tensor objective =
      d.critic->forward(s, MaskedSoftmax(d.actor->forward(s), mask)).mean();
  (-objective).backward();
  d.actor_opt.step();

  Polyak(*d.target_actor, *d.actor, config_.polyak);
  Polyak(*d.target_critic, *d.critic, config_.polyak);
  ++d.iterations;
  return {critic_loss.item<double>(), objective.item<double>()};
}

void MajaDdpg::InitActorFrom(const LearnedPolicyModel& m) {
  if (m.kind != config_.kind || (m.kind == LearnedPolicyKind::kCentral && m.n_r != config_.n_r))
    throw std::invalid_argument("the policy is of another kind or N_r than this learner");
  torch::NoGradGuard no_grad;
  const auto& children = impl_->actor->net->children();
  size_t k = 0;
  for (size_t c = 0; c < children.size(); ++c) {
    auto* lin = children[c]->as<torch::nn::Linear>();
    if (!lin) continue;
    if (k == m.network.layers.size())
      throw std::invalid_argument("the policy's network has fewer layers than the actor");
    const DenseLayer& layer = m.network.layers[k++];
    const bool relu = c + 1 < children.size() && children[c + 1]->as<torch::nn::ReLU>();
    if ((layer.activation == Activation::kRelu) != relu)
      throw std::invalid_argument("the policy's activations are not the actor's");
    if (layer.weight.rows() != lin->weight.size(0) || layer.weight.cols() != lin->weight.size(1))
      throw std::invalid_argument("the policy's layers are not the actor's shape");
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w = layer.weight;
    lin->weight.copy_(
        torch::from_blob(const_cast<double*>(w.data()), {w.rows(), w.cols()}, torch::kFloat64));
    lin->bias.copy_(torch::from_blob(const_cast<double*>(layer.bias.data()), {layer.bias.size()},
                                     torch::kFloat64));
  }
  if (k != m.network.layers.size())
    throw std::invalid_argument("the policy's network has more layers than the actor");
  CopyParameters(*impl_->target_actor, *impl_->actor);
}

LearnedPolicyModel MajaDdpg::ExportPolicy(const FeatureScales& scales,
                                          const std::string& metadata_json) const {
  LearnedPolicyModel m;
  m.kind = config_.kind;
  m.n_r = config_.n_r;
  m.scales = scales;
  m.metadata_json = metadata_json;
  const auto& children = impl_->actor->net->children();
  for (size_t i = 0; i < children.size(); ++i) {
    auto* lin = children[i]->as<torch::nn::Linear>();
    if (!lin) {
      if (!children[i]->as<torch::nn::ReLU>())
        throw std::logic_error("export: an actor layer that is neither Linear nor ReLU");
      m.network.layers.back().activation = Activation::kRelu;
      continue;
    }
    const torch::Tensor w = lin->weight.detach().to(torch::kFloat64).contiguous();
    const torch::Tensor b = lin->bias.detach().to(torch::kFloat64).contiguous();
    DenseLayer layer;
    layer.weight =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            w.data_ptr<double>(), w.size(0), w.size(1));
    layer.bias = Eigen::Map<const Eigen::VectorXd>(b.data_ptr<double>(), b.size(0));
    m.network.layers.push_back(std::move(layer));
  }
  return m;
}

void MajaDdpg::SaveCheckpoint(const std::string& path) const {
  const Impl& d = *impl_;
  torch::serialize::OutputArchive ar;
  auto nested = [&ar](const std::string& key, const auto& saver) {
    torch::serialize::OutputArchive sub;
    saver(sub);
    ar.write(key, sub);
  };
  nested("actor", [&](auto& a) { d.actor->save(a); });
  nested("target_actor", [&](auto& a) { d.target_actor->save(a); });
  nested("critic", [&](auto& a) { d.critic->save(a); });
  nested("target_critic", [&](auto& a) { d.target_critic->save(a); });
  nested("actor_opt", [&](auto& a) { d.actor_opt.save(a); });
  nested("critic_opt", [&](auto& a) { d.critic_opt.save(a); });
  std::ostringstream rng;
  rng << d.draws;
  std::string text = rng.str();
  ar.write("draws",
           torch::from_blob(text.data(), {static_cast<long>(text.size())}, torch::kUInt8).clone());
  ar.write("iterations", torch::full({1}, d.iterations, torch::kInt64));
  const long tuples = d.s.defined() ? d.s.size(0) : 0;
  ar.write("learning", BytesTensor(IdentityText(LearningIdentity(config_, tuples))));
  // Beside the file and renamed onto it: never a half-written checkpoint, and
  // never a directory or another non-regular file replaced.
  OutputFile file(path, "--checkpoint", /*overwrite=*/true);
  ar.save_to(file.staging().string());
  file.Commit();
}

void MajaDdpg::LoadCheckpoint(const std::string& path) {
  Impl& d = *impl_;
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path);
    // Checkpoints before the identity was recorded have none: resumed as before.
    torch::Tensor learning;
    if (ar.try_read("learning", learning)) {
      const long tuples = d.s.defined() ? d.s.size(0) : 0;
      const std::string found = TensorBytes(learning);
      for (const auto& [key, value] : LearningIdentity(config_, tuples)) {
        const std::string item = ";" + key + "=" + value + ";";
        if (found.find(item) != std::string::npos) continue;
        const auto at = found.find(";" + key + "=");
        const std::string theirs =
            at == std::string::npos
                ? "none"
                : found.substr(at + key.size() + 2, found.find(';', at + 1) - at - key.size() - 2);
        throw std::invalid_argument(path + ": a checkpoint of another learning (its " + key +
                                    " is " + theirs + ", this learning's " + value +
                                    "); remove it or give another --checkpoint");
      }
    }
    auto nested = [&ar](const std::string& key, const auto& loader) {
      torch::serialize::InputArchive sub;
      ar.read(key, sub);
      loader(sub);
    };
    nested("actor", [&](auto& a) { d.actor->load(a); });
    nested("target_actor", [&](auto& a) { d.target_actor->load(a); });
    nested("critic", [&](auto& a) { d.critic->load(a); });
    nested("target_critic", [&](auto& a) { d.target_critic->load(a); });
    nested("actor_opt", [&](auto& a) { d.actor_opt.load(a); });
    nested("critic_opt", [&](auto& a) { d.critic_opt.load(a); });
    torch::Tensor draws, it;
    ar.read("draws", draws);
    ar.read("iterations", it);
    std::istringstream in(TensorBytes(draws));
    in >> d.draws;
    d.iterations = it.item<int64_t>();
    if (d.iterations < 0 || !in) throw std::invalid_argument(path + ": a damaged checkpoint");
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    throw std::invalid_argument(path + ": not a checkpoint of this learner (" +
                                what.substr(0, what.find('\n')) + ")");
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw std::invalid_argument(path + ": not a checkpoint of this learner (" +
                                what.substr(0, what.find('\n')) + ")");
  }
}

std::string TorchVersion() {
  return "libtorch " + std::to_string(TORCH_VERSION_MAJOR) + "." +
         std::to_string(TORCH_VERSION_MINOR) + "." + std::to_string(TORCH_VERSION_PATCH);
}

}  // namespace intman::training
