// Pinocchio's kernels timed in C++ for `cargo xtask bench-compare --robots` (built by the xtask
// against the headers and libraries of the `pin` wheel in benches/compare/.venv, with Eigen from
// Debian's libeigen3-dev; nothing of Pinocchio's is compiled but this file's templates).
//
//   pin_bench NAME MODEL STATES ROUNDS ROUND_SECONDS
//
// MODEL (written by crates/brunovsky-robot/examples/bench_robots.rs from `Robot::chain`): one
// body per line, `kind ax ay az R00 .. R22 px py pz m cx cy cz Ixx Ixy Ixz Iyy Iyz Izz` (kind 0
// revolute, 1 prismatic; the placement in the previous joint's frame; the inertia in the joint
// frame about the centre of mass). The model is built with addJoint / appendBodyToJoint as
// Pinocchio's URDF parser builds it (RX/RY/RZ or PX/PY/PZ for a positive coordinate axis, the
// Unaligned joints otherwise): the wheel ships no urdfdom headers to compile the parser against,
// and crates/brunovsky-robot/tests/pinocchio.rs checks that `buildModelFromUrdf` of the same
// robot gives the same M, C, G, rnea and aba to 1e-12.
//
// STATES (written by crates/brunovsky-robot/examples/bench_robots.rs): a line `n gx gy gz`, a
// line of n armature values, then one line per state of 4n numbers: q, qd, qdd, tau.
// Prints one JSON line per kernel, {"robot": NAME, "kernel": K, "seconds": S}, with S the best
// time per call of ROUNDS rounds, each a loop over the states repeated to last ROUND_SECONDS.

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"

struct State {
  Eigen::VectorXd q, qd, qdd, tau;
};

static double best_time(const std::vector<State>& states, int rounds, double round_s,
                        const std::function<void(const State&)>& f) {
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  for (const auto& s : states) f(s);
  double once = std::chrono::duration<double>(clock::now() - t0).count();
  if (once < 1e-9) once = 1e-9;
  long reps = static_cast<long>(round_s / once) + 1;
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < rounds; ++r) {
    auto t1 = clock::now();
    for (long k = 0; k < reps; ++k)
      for (const auto& s : states) f(s);
    double dt = std::chrono::duration<double>(clock::now() - t1).count() / (reps * states.size());
    if (dt < best) best = dt;
  }
  return best;
}

int main(int argc, char** argv) {
  if (argc != 6) {
    std::cerr << "usage: pin_bench NAME MODEL STATES ROUNDS ROUND_SECONDS\n";
    return 2;
  }
  const std::string name = argv[1];
  pinocchio::Model model;
  {
    std::ifstream mf(argv[2]);
    pinocchio::JointIndex parent = 0;
    int kind;
    int count = 0;
    while (mf >> kind) {
      double v[25];
      for (double& x : v) mf >> x;
      if (!mf) {
        std::cerr << "pin_bench: " << argv[2] << ": short line\n";
        return 2;
      }
      Eigen::Vector3d axis(v[0], v[1], v[2]);
      Eigen::Matrix3d r;
      r << v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11];
      Eigen::Vector3d p(v[12], v[13], v[14]);
      Eigen::Vector3d com(v[16], v[17], v[18]);
      Eigen::Matrix3d ic;
      ic << v[19], v[20], v[21], v[20], v[22], v[23], v[21], v[23], v[24];
      pinocchio::SE3 placement(r, p);
      const std::string jn = "joint" + std::to_string(++count);
      pinocchio::JointIndex id;
      const bool ux = axis == Eigen::Vector3d::UnitX(), uy = axis == Eigen::Vector3d::UnitY(),
                 uz = axis == Eigen::Vector3d::UnitZ();
      if (kind == 0) {
        if (ux) id = model.addJoint(parent, pinocchio::JointModelRX(), placement, jn);
        else if (uy) id = model.addJoint(parent, pinocchio::JointModelRY(), placement, jn);
        else if (uz) id = model.addJoint(parent, pinocchio::JointModelRZ(), placement, jn);
        else id = model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), placement, jn);
      } else {
        if (ux) id = model.addJoint(parent, pinocchio::JointModelPX(), placement, jn);
        else if (uy) id = model.addJoint(parent, pinocchio::JointModelPY(), placement, jn);
        else if (uz) id = model.addJoint(parent, pinocchio::JointModelPZ(), placement, jn);
        else id = model.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(axis), placement, jn);
      }
      model.appendBodyToJoint(id, pinocchio::Inertia(v[15], com, ic));
      parent = id;
    }
  }
  std::ifstream in(argv[3]);
  int n;
  double gx, gy, gz;
  in >> n >> gx >> gy >> gz;
  if (!in || n != model.nv) {
    std::cerr << "pin_bench: " << argv[3] << ": expected n = " << model.nv << "\n";
    return 2;
  }
  model.gravity.linear() << gx, gy, gz;
  for (int i = 0; i < n; ++i) in >> model.armature[i];
  std::vector<State> states;
  while (true) {
    State s{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
    for (Eigen::VectorXd* v : {&s.q, &s.qd, &s.qdd, &s.tau})
      for (int i = 0; i < n; ++i) in >> (*v)[i];
    if (!in) break;
    states.push_back(s);
  }
  const int rounds = std::stoi(argv[4]);
  const double round_s = std::stod(argv[5]);
  pinocchio::Data data(model);
  double sink = 0.0;
  auto row = [&](const char* kernel, const std::function<void(const State&)>& f) {
    double t = best_time(states, rounds, round_s, f);
    std::printf("{\"robot\": \"%s\", \"kernel\": \"%s\", \"seconds\": %.6e}\n", name.c_str(), kernel, t);
  };
  row("id", [&](const State& s) { sink += pinocchio::rnea(model, data, s.q, s.qd, s.qdd)[0]; });
  row("m", [&](const State& s) { sink += pinocchio::crba(model, data, s.q)(0, 0); });
  row("c", [&](const State& s) { sink += pinocchio::computeCoriolisMatrix(model, data, s.q, s.qd)(0, 0); });
  row("g", [&](const State& s) { sink += pinocchio::computeGeneralizedGravity(model, data, s.q)[0]; });
  row("mcg", [&](const State& s) {
    sink += pinocchio::crba(model, data, s.q)(0, 0);
    sink += pinocchio::computeCoriolisMatrix(model, data, s.q, s.qd)(0, 0);
    sink += pinocchio::computeGeneralizedGravity(model, data, s.q)[0];
  });
  row("fd", [&](const State& s) { sink += pinocchio::aba(model, data, s.q, s.qd, s.tau)[0]; });
  std::fprintf(stderr, "pin_bench %s: checksum %g\n", name.c_str(), sink);
  return 0;
}
