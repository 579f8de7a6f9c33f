// Times Pinocchio's articulated-body algorithm, pinocchio::aba(model, data, q, v, tau), on the
// serial chain of a URDF from its root to a tip frame: the reference a Rust ABA is measured against.
//
//   aba_bench URDF TIP [--robot NAME] [--states M] [--seed S] [--min-time SECONDS] [--wheel]
//             [--dump FILE]
//
// - The URDF is reduced to the chain from the root to TIP: every joint not on it is locked at
//   its neutral configuration (zero) with pinocchio::buildReducedModel, as
//   tests/python/pinocchio_oracle.py's load_chain does.
// - M (1000) random states, fixed seed: q uniform within the joint limits where finite, else in
//   [-pi, pi]; v in [-2, 2]; tau in [-5, 5]. Drawn from std::mt19937_64 with our own mapping to
//   [0, 1) (53 bits), so the states do not depend on the standard library's distributions.
// - One warm-up pass, then 7 samples; each runs whole passes over the M states until it has
//   taken at least --min-time (0.3 s). Prints the median sample as
//   `pinocchio aba <robot> N=<nv>: <ns> ns per call`.
// - --wheel times the wheel's own compiled instantiation (aba on Eigen::Ref arguments, built
//   with the wheel's flags, in libpinocchio_default.so) instead of the header templates
//   instantiated here with this file's flags (build.sh: -O3, baseline x86-64).
// - --dump FILE writes the states and Pinocchio's accelerations as CSV: a header line
//   q0..,v0..,tau0..,ddq0.. then one line per state, every number with 17 significant digits
//   (round-trips a double), so a Rust bench can time the same states and compare accelerations.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace
{
  using Vector = Eigen::VectorXd;

  [[noreturn]] void usage(const char * message)
  {
    std::fprintf(
      stderr,
      "aba_bench: %s\nusage: aba_bench URDF TIP [--robot NAME] [--states M] [--seed S] "
      "[--min-time SECONDS] [--wheel] [--dump FILE]\n",
      message);
    std::exit(2);
  }

  struct Rng
  {
    std::mt19937_64 engine;
    explicit Rng(std::uint64_t seed)
    : engine(seed)
    {
    }
    double uniform(double lo, double hi)
    {
      const double unit = static_cast<double>(engine() >> 11) * 0x1.0p-53; // [0, 1)
      return lo + (hi - lo) * unit;
    }
  };

  bool finite_limit(double value)
  {
    return std::isfinite(value) && std::abs(value) < 1e300; // Pinocchio's "no limit" is +-max double
  }

  std::string stem(const std::string & path)
  {
    const std::size_t slash = path.find_last_of('/');
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    const std::size_t dot = name.find_last_of('.');
    return dot == std::string::npos ? name : name.substr(0, dot);
  }

  // The chain from the root to the tip frame's joint; every other joint locked at neutral.
  pinocchio::Model load_chain(const std::string & urdf, const std::string & tip)
  {
    pinocchio::Model full;
    pinocchio::urdf::buildModel(urdf, full);
    if (!full.existFrame(tip))
    {
      std::string names;
      for (const auto & frame : full.frames)
        names += " " + frame.name;
      throw std::runtime_error("no frame '" + tip + "' in " + urdf + "; frames:" + names);
    }
    const pinocchio::JointIndex tip_joint = full.frames[full.getFrameId(tip)].parentJoint;
    const auto & support = full.supports[tip_joint];
    const std::set<pinocchio::JointIndex> chain(support.begin(), support.end());
    std::vector<pinocchio::JointIndex> lock;
    for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(full.njoints); ++j)
      if (!chain.count(j))
        lock.push_back(j);
    if (lock.empty())
      return full;
    pinocchio::Model reduced;
    pinocchio::buildReducedModel(full, lock, pinocchio::neutral(full), reduced);
    return reduced;
  }

  struct States
  {
    std::vector<Vector> q, v, tau;
  };

  States random_states(const pinocchio::Model & model, int count, std::uint64_t seed)
  {
    Rng rng(seed);
    States states;
    for (int i = 0; i < count; ++i)
    {
      Vector q(model.nq), v(model.nv), tau(model.nv);
      for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j)
      {
        const auto & joint = model.joints[j];
        const int iq = joint.idx_q(), nq = joint.nq(), nv = joint.nv();
        if (nq == nv)
        {
          for (int k = iq; k < iq + nq; ++k)
          {
            double lo = model.lowerPositionLimit[k], hi = model.upperPositionLimit[k];
            if (!(finite_limit(lo) && finite_limit(hi)))
              lo = -M_PI, hi = M_PI;
            q[k] = rng.uniform(lo, hi);
          }
        }
        else if (nq == 2 && nv == 1) // revolute unbounded: (cos, sin)
        {
          const double angle = rng.uniform(-M_PI, M_PI);
          q[iq] = std::cos(angle);
          q[iq + 1] = std::sin(angle);
        }
        else
          throw std::runtime_error("joint " + model.names[j] + ": unsupported nq/nv");
      }
      for (int k = 0; k < model.nv; ++k)
        v[k] = rng.uniform(-2.0, 2.0);
      for (int k = 0; k < model.nv; ++k)
        tau[k] = rng.uniform(-5.0, 5.0);
      states.q.push_back(q);
      states.v.push_back(v);
      states.tau.push_back(tau);
    }
    return states;
  }

  // One pass over all states; returns a checksum so the calls cannot be optimised away.
  template<bool wheel>
  double pass(const pinocchio::Model & model, pinocchio::Data & data, const States & states)
  {
    double sum = 0.0;
    const std::size_t count = states.q.size();
    for (std::size_t i = 0; i < count; ++i)
    {
      if (wheel)
      {
        // Exactly the signature the wheel instantiates (extern template with
        // PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION): its compiled code is called.
        const Eigen::Ref<const Vector> q(states.q[i]), v(states.v[i]), tau(states.tau[i]);
        sum += pinocchio::aba(model, data, q, v, tau)[0];
      }
      else
        sum += pinocchio::aba(model, data, states.q[i], states.v[i], states.tau[i])[0];
    }
    return sum;
  }

  template<bool wheel>
  double median_ns_per_call(
    const pinocchio::Model & model, pinocchio::Data & data, const States & states, double min_time)
  {
    using clock = std::chrono::steady_clock;
    volatile double sink = pass<wheel>(model, data, states); // warm-up
    std::vector<double> samples;
    for (int sample = 0; sample < 7; ++sample)
    {
      long calls = 0;
      const auto start = clock::now();
      double elapsed = 0.0;
      do
      {
        sink = sink + pass<wheel>(model, data, states);
        calls += static_cast<long>(states.q.size());
        elapsed = std::chrono::duration<double>(clock::now() - start).count();
      } while (elapsed < min_time);
      samples.push_back(elapsed * 1e9 / static_cast<double>(calls));
    }
    std::sort(samples.begin(), samples.end());
    return samples[samples.size() / 2];
  }

  void dump(const std::string & path, const pinocchio::Model & model, const States & states)
  {
    std::FILE * file = std::fopen(path.c_str(), "w");
    if (!file)
      throw std::runtime_error("cannot write " + path);
    pinocchio::Data data(model);
    const char * names[] = {"q", "v", "tau", "ddq"};
    const int sizes[] = {model.nq, model.nv, model.nv, model.nv};
    bool first = true;
    for (int block = 0; block < 4; ++block)
      for (int k = 0; k < sizes[block]; ++k)
      {
        std::fprintf(file, "%s%s%d", first ? "" : ",", names[block], k);
        first = false;
      }
    std::fputc('\n', file);
    for (std::size_t i = 0; i < states.q.size(); ++i)
    {
      const Vector ddq = pinocchio::aba(model, data, states.q[i], states.v[i], states.tau[i]);
      const Vector * rows[] = {&states.q[i], &states.v[i], &states.tau[i], &ddq};
      first = true;
      for (const Vector * row : rows)
        for (Eigen::Index k = 0; k < row->size(); ++k)
        {
          std::fprintf(file, "%s%.17g", first ? "" : ",", (*row)[k]);
          first = false;
        }
      std::fputc('\n', file);
    }
    if (std::fclose(file) != 0)
      throw std::runtime_error("error writing " + path);
  }
} // namespace

int main(int argc, char ** argv)
{
  std::vector<std::string> positional;
  std::string robot, dump_path;
  int count = 1000;
  std::uint64_t seed = 20240601;
  double min_time = 0.3;
  bool wheel = false;
  for (int i = 1; i < argc; ++i)
  {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc)
        usage(("missing value after " + arg).c_str());
      return argv[++i];
    };
    if (arg == "--robot")
      robot = value();
    else if (arg == "--dump")
      dump_path = value();
    else if (arg == "--states")
      count = std::atoi(value().c_str());
    else if (arg == "--seed")
      seed = std::strtoull(value().c_str(), nullptr, 10);
    else if (arg == "--min-time")
      min_time = std::atof(value().c_str());
    else if (arg == "--wheel")
      wheel = true;
    else if (arg.size() > 1 && arg[0] == '-')
      usage(("unknown option " + arg).c_str());
    else
      positional.push_back(arg);
  }
  if (positional.size() != 2)
    usage("expected URDF and TIP");
  if (count < 1)
    usage("--states must be at least 1");
  if (robot.empty())
    robot = stem(positional[0]);

  try
  {
    const pinocchio::Model model = load_chain(positional[0], positional[1]);
    pinocchio::Data data(model);
    const States states = random_states(model, count, seed);
    if (!dump_path.empty())
      dump(dump_path, model, states);
    const double ns = wheel ? median_ns_per_call<true>(model, data, states, min_time)
                            : median_ns_per_call<false>(model, data, states, min_time);
    std::printf(
      "pinocchio aba%s %s N=%d: %.1f ns per call\n", wheel ? " (wheel build)" : "", robot.c_str(),
      model.nv, ns);
  }
  catch (const std::exception & error)
  {
    std::fprintf(stderr, "aba_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
