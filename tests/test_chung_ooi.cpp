// Chung & Ooi (2011)'s eight benchmark tests (core/chung_ooi.hpp): the suite's quick run passes every analytic check
// (2 %, transitions 1 degree), and the references it checks against are themselves checked: the one-contact
// equations of motion against closed forms, the rigid-body impulses against the conservation laws.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <set>

#include "core/chung_ooi.hpp"
#include "core/scene.hpp"

using namespace rd;

TEST_CASE("Chung & Ooi tests 1-8: every analytic value within 2 %, every transition within 1 degree (quick run)", "[verify][chung-ooi]") {
  ChungOoiOptions o;
  o.quick = true;
  const std::vector<ChungOoiRow> rows = run_chung_ooi(o);
  std::set<int> tests;
  std::map<int, int> transitions;
  int asserted = 0;
  for (const ChungOoiRow& r : rows) {
    tests.insert(r.test);
    if (!r.asserted()) continue;
    ++asserted;
    if (r.quantity.rfind("transition", 0) == 0) ++transitions[r.test];
    INFO("test " << r.test << " " << r.law << " " << r.dim << "D " << r.setting << " " << r.x_name << " " << r.x << ": " << r.quantity << " "
                  << r.measured << " against " << r.reference);
    CHECK(r.ok());
  }
  CHECK(tests == std::set<int>{1, 2, 3, 4, 5, 6, 7, 8});
  CHECK(asserted >= 150);
  // one transition per law and dimension: tests 4-5 Hertz-Mindlin 3D, linear 3D and 2D; 6-8 both laws in 3D
  CHECK(transitions == std::map<int, int>{{4, 3}, {5, 3}, {6, 2}, {7, 2}, {8, 2}});
  // test 4's transition is Kharaz et al.'s 32.5 degrees for spheres (tan theta_c = 3.5 mu (1 + e), mu 0.092, e 0.98)
  for (const ChungOoiRow& r : rows)
    if (r.test == 4 && r.dim == 3 && r.quantity.rfind("transition", 0) == 0) CHECK(r.measured == Approx(32.5).margin(1.0));
  // the sticking regime is reported, not asserted: below the transition the compliant contact leaves the rigid body
  bool differs = false;
  for (const ChungOoiRow& r : rows)
    if (r.test == 4 && !r.asserted() && r.x < 20 && r.quantity.rfind("tangential", 0) == 0) differs = differs || std::fabs(r.error()) > 0.05;
  CHECK(differs);
}

TEST_CASE("Chung & Ooi references: the one-contact equation of motion gives the closed-form restitution", "[verify][chung-ooi]") {
  for (double e : {0.1, 0.3, 0.5, 0.8, 0.95}) {
    const double beta = damping_ratio_from_restitution(e);
    INFO("e " << e << " beta " << beta);
    // linear spring-dashpot: e = exp(-pi beta / sqrt(1 - beta^2)) exactly
    CHECK(restitution_ode(NormalModel::linear, beta) == Approx(e).epsilon(1e-6));
    // Hertz with the Tsuji dashpot in the 2 sqrt(5/6) beta sqrt(S_n m*) form: the same map (measured, to 1e-6)
    CHECK(restitution_ode(NormalModel::hertz_mindlin, beta) == Approx(e).epsilon(1e-5));
    // without tension the contact ends earlier, so more energy comes back
    CHECK(restitution_ode(NormalModel::linear, beta, true) > e + 1e-6);
    CHECK(restitution_ode(NormalModel::hertz_mindlin, beta, true) > e + 1e-6);
  }
  CHECK(restitution_ode(NormalModel::hertz_mindlin, 0.0) == Approx(1.0).epsilon(1e-6));
  // overdamped: no rebound within the window
  CHECK(restitution_ode(NormalModel::linear, 20.0) < 0.01);
}

TEST_CASE("Chung & Ooi references: rigid-body impacts conserve momentum and angular momentum about the contact point", "[verify][chung-ooi]") {
  ImpactCase c;
  c.dim = 3;
  c.a = {0.1, 2699, {-0.2, 0.05, 0}, {0, 0, 3.0}};
  c.b = {0.05, 2699, {0.2, 0, 0}, {0, 0, -1.0}};
  const double ma = body_mass(3, c.a), mb = body_mass(3, c.b), Ia = body_inertia(3, c.a), Ib = body_inertia(3, c.b);
  CHECK(Ia == Approx(0.4 * ma * 0.01));
  for (double mu : {0.02, 0.05, 0.4, 5.0}) {  // sliding throughout (slip 0.2 m/s against a limit 2.1 mu m/s), and stopped
    const RigidImpact r = rigid_impact(c, 0.5, mu);
    INFO("mu " << mu);
    CHECK(r.gross_sliding == (mu < 0.1));
    CHECK(ma * r.va[0] + mb * r.vb[0] == Approx(ma * c.a.v[0] + mb * c.b.v[0]).margin(1e-12));
    CHECK(ma * r.va[1] + mb * r.vb[1] == Approx(ma * c.a.v[1] + mb * c.b.v[1]).margin(1e-12));
    // each body's angular momentum about its contact point (a's at -R_a x, b's at +R_b x) is unchanged by the contact
    CHECK(Ia * r.wa[2] + 0.1 * ma * r.va[1] == Approx(Ia * c.a.w[2] + 0.1 * ma * c.a.v[1]).margin(1e-12));
    CHECK(Ib * r.wb[2] - 0.05 * mb * r.vb[1] == Approx(Ib * c.b.w[2] - 0.05 * mb * c.b.v[1]).margin(1e-12));
    CHECK(r.vb[0] - r.va[0] == Approx(-0.5 * (c.b.v[0] - c.a.v[0])));  // restitution of the normal approach
    const double slip = (r.va[1] - r.wa[2] * 0.1) - (r.vb[1] + r.wb[2] * 0.05);
    if (!r.gross_sliding) CHECK(slip == Approx(0.0).margin(1e-12));  // stopped: rolling off
    else CHECK(slip * r.slip0 > 0.0);
  }
}
