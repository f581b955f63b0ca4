// SGD and Adam against PyTorch's update rules, and state save/restore.
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/optimizer.h>

#include <sstream>

using namespace pcl_dgr::sparse;

namespace {
struct Pair {
  Parameter a{"a", {2}, true};
  Parameter b{"b", {3}, true};
  std::vector<Parameter*> list() { return {&a, &b}; }
};

void setGrad(Parameter& p, const std::vector<float>& g) { std::copy(g.begin(), g.end(), p.grad()); }
} // namespace

TEST_CASE("SGD with momentum and weight decay follows torch.optim.SGD", "[sparse][optimizer]")
{
  Pair p;
  p.a.data()[0] = 1.0f;
  p.a.data()[1] = -2.0f;
  SGD sgd({&p.a}, 0.1, 0.9, 0.01);
  setGrad(p.a, {0.5f, 0.25f});
  sgd.step();
  CHECK(p.a.data()[0] == Approx(0.949).epsilon(1e-6));
  CHECK(p.a.data()[1] == Approx(-2.023).epsilon(1e-6));
  sgd.step(); // same gradient: buf = 0.9 buf + (g + wd p)
  CHECK(p.a.data()[0] == Approx(0.852151).epsilon(1e-5));
  CHECK(p.a.data()[1] == Approx(-2.066677).epsilon(1e-5));
  sgd.setLearningRate(0.0);
  sgd.step();
  CHECK(p.a.data()[0] == Approx(0.852151).epsilon(1e-5));
  CHECK(sgd.learningRate() == 0.0);
  // Plain SGD, and parameters without a gradient are skipped.
  Parameter q("q", {1}, true);
  q.data()[0] = 3.0f;
  SGD plain({&q}, 0.5);
  plain.step();
  CHECK(q.data()[0] == 3.0f);
  q.grad()[0] = 2.0f;
  plain.step();
  CHECK(q.data()[0] == 2.0f);
}

TEST_CASE("Adam follows torch.optim.Adam", "[sparse][optimizer]")
{
  Pair p;
  p.a.data()[0] = 1.0f;
  p.a.data()[1] = -2.0f;
  Adam adam({&p.a}, 0.1, {0.9, 0.999}, 1e-8);
  setGrad(p.a, {0.5f, 0.25f});
  adam.step(); // first step moves by lr * sign(g)
  CHECK(p.a.data()[0] == Approx(0.9).epsilon(1e-6));
  CHECK(p.a.data()[1] == Approx(-2.1).epsilon(1e-6));
  setGrad(p.a, {-0.5f, 0.25f});
  adam.step();
  CHECK(p.a.data()[0] == Approx(0.9 + 0.1 * (0.005 / 0.19) / 0.5).epsilon(1e-5));
  CHECK(p.a.data()[1] == Approx(-2.2).epsilon(1e-5));

  // Several steps against a double-precision reference with weight decay.
  Parameter w("w", {4}, true);
  std::vector<double> ref = {0.3, -0.7, 1.1, 0.0}, m(4, 0), v(4, 0);
  for (int i = 0; i < 4; ++i)
    w.data()[i] = static_cast<float>(ref[static_cast<size_t>(i)]);
  Adam a2({&w}, 0.05, {0.8, 0.99}, 1e-6, 0.01);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int t = 1; t <= 6; ++t) {
    for (int i = 0; i < 4; ++i) {
      const float g = u(rng);
      w.grad()[i] = g;
      const double d = g + 0.01 * ref[static_cast<size_t>(i)];
      m[static_cast<size_t>(i)] = 0.8 * m[static_cast<size_t>(i)] + 0.2 * d;
      v[static_cast<size_t>(i)] = 0.99 * v[static_cast<size_t>(i)] + 0.01 * d * d;
      const double mh = m[static_cast<size_t>(i)] / (1 - std::pow(0.8, t));
      const double vh = v[static_cast<size_t>(i)] / (1 - std::pow(0.99, t));
      ref[static_cast<size_t>(i)] -= 0.05 * mh / (std::sqrt(vh) + 1e-6);
    }
    a2.step();
  }
  for (int i = 0; i < 4; ++i)
    CHECK(w.data()[i] == Approx(ref[static_cast<size_t>(i)]).epsilon(1e-5));
}

TEST_CASE("optimizer state saves and restores (resume gives identical steps)", "[sparse][optimizer]")
{
  for (int kind = 0; kind < 2; ++kind) {
    Pair p1, p2;
    auto make = [&](Pair& p) -> std::unique_ptr<Optimizer> {
      if (kind == 0)
        return std::make_unique<SGD>(p.list(), 0.1, 0.8, 1e-4);
      return std::make_unique<Adam>(p.list(), 0.01);
    };
    auto o1 = make(p1);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    auto grads = [&](Pair& p, unsigned s) {
      std::mt19937 r(s);
      for (Parameter* q : p.list())
        for (int64_t i = 0; i < q->numel(); ++i)
          q->grad()[i] = u(r);
    };
    for (unsigned s = 0; s < 3; ++s) {
      grads(p1, s);
      o1->step();
    }
    std::stringstream state;
    o1->saveState(state);
    for (Parameter* q : p2.list())
      std::copy(p1.list()[q == &p2.a ? 0 : 1]->data(), p1.list()[q == &p2.a ? 0 : 1]->data() + q->numel(), q->data());
    auto o2 = make(p2);
    o2->loadState(state);
    for (unsigned s = 3; s < 6; ++s) {
      grads(p1, s);
      grads(p2, s);
      o1->step();
      o2->step();
    }
    for (int i = 0; i < 3; ++i)
      CHECK(p1.b.data()[i] == p2.b.data()[i]);
    (void)rng;
  }
  // Mismatches are reported.
  Pair p;
  SGD sgd(p.list(), 0.1, 0.9);
  Adam adam(p.list(), 0.1);
  std::stringstream s1;
  sgd.saveState(s1);
  CHECK_THROWS_AS(adam.loadState(s1), std::runtime_error);
  Parameter other("other", {2}, true);
  SGD sgd2({&other}, 0.1, 0.9);
  std::stringstream s2;
  sgd.saveState(s2);
  CHECK_THROWS_AS(sgd2.loadState(s2), std::runtime_error);
  std::stringstream s3(std::string("PDGROPT1"));
  CHECK_THROWS_AS(sgd.loadState(s3), std::runtime_error);
}
