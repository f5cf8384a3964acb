// [roller] keys: the machine (drum or impact module), its excitation, frame, schedule and supports.
#include <fmt/format.h>

#include <cmath>

#include "core/scene_node.hpp"

namespace rd::scene_detail {

void parse_roller(Node& r, Scene& s) {
  EngineConfig& ec = s.engine;
  const int D = ec.dim;
  RollerSpec rs;
  const bool polygon = r.string_or("shape", "drum", {"drum", "polygon"}) == "polygon";
  if (polygon) {
    rs.shape = RollerSpec::Shape::polygon;
    rs.sides = static_cast<int>(r.integer_or("sides", 4, 3, kMaxBodyVertices));
    rs.size = r.number("size", 0.0, kInf, "m", true);
    rs.radius = r.number_or("corner_radius", 0.0, 0.0, 0.5 * rs.size * (1.0 - 1e-9), "m");
  } else {
    rs.radius = 0.5 * r.number("diameter", 0.0, kInf, "m", true);
  }
  if (D == 3) rs.half_width = 0.5 * r.number("width", 0.0, kInf, "m", true);
  rs.lane_y = D == 3 ? r.number_or("lane_y", 0.5 * (ec.domain_lo[1] + ec.domain_hi[1]), ec.domain_lo[1], ec.domain_hi[1], "m") : 0.0;
  rs.mass = r.number("mass", 0.0, kInf, "kg", true);
  rs.inertia = r.number_or("inertia", 0.0, 0.0, kInf, "kg m^2");
  rs.start_angle = r.number_or("start_angle", 0.0, -kInf, kInf, "rad");
  for (Node& sp : r.tables("support")) {
    SupportSpec su;
    su.x_min = sp.number("x_min", -kInf, kInf, "m");
    su.x_max = sp.number("x_max", su.x_min, kInf, "m", true);
    if (sp.has("height") && sp.get("height").is_string()) {
      if (sp.string("height") != "surface") sp.fail("height", "must be \"surface\" (the bed's highest particle top) or a height in m");
      su.height_from_surface = true;
    } else {
      su.height = sp.number("height", -kInf, kInf, "m");
    }
    su.stiffness = sp.number("stiffness", 0.0, kInf, "N/m", true);
    su.damping_ratio = sp.number_or("damping_ratio", su.damping_ratio, 0.0, 1.0, "-");
    su.friction = sp.number_or("friction", su.friction, 0.0, 100.0, "-");
    sp.finish();
    rs.supports.push_back(su);
  }
  if (rs.supports.size() > static_cast<std::size_t>(kMaxSupports))
    r.fail("support", fmt::format("{} [[roller.support]] blocks; at most {} (kernels/machine.hpp kMaxSupports)", rs.supports.size(), kMaxSupports));
  rs.frame_mass = r.number_or("frame_mass", 0.0, 0.0, kInf, "kg");
  rs.frame_inertia = r.boolean_or("frame_inertia", true);
  if (rs.frame_mass > 0.0 && rs.frame_inertia) {
    rs.k_df = r.number("coupling_stiffness", 0.0, kInf, "N/m", true);
    if (r.has("coupling_damping") && r.has("coupling_damping_ratio"))
      r.fail("coupling_damping", "give coupling_damping (kg/s) or coupling_damping_ratio, not both");
    if (r.has("coupling_damping_ratio"))
      rs.c_df = 2.0 * r.number("coupling_damping_ratio", 0.0, 10.0, "-") * std::sqrt(rs.k_df * rs.mass * rs.frame_mass / (rs.mass + rs.frame_mass));
    else
      rs.c_df = r.number_or("coupling_damping", 0.0, 0.0, kInf, "kg/s");
  }
  if (r.has("force_amplitude") && r.has("eccentric_moment")) r.fail("force_amplitude", "give force_amplitude (N) or eccentric_moment (kg m), not both");
  rs.force_amplitude = r.number_or("force_amplitude", 0.0, 0.0, kInf, "N");
  rs.eccentric_moment = r.number_or("eccentric_moment", 0.0, 0.0, kInf, "kg m");
  rs.frequency = r.number_or("frequency", 0.0, 0.0, 1e4, "Hz");
  rs.ramp_time = r.number_or("ramp_time", 0.0, 0.0, kInf, "s");
  rs.rotation_free = r.string_or("rotation", "free", {"free", "prescribed"}) == "free";
  rs.x_start = r.number("x_start", ec.domain_lo[0], ec.domain_hi[0], "m");
  rs.x_end = r.number("x_end", -kInf, kInf, "m");
  const double reach = rs.reach();
  if (rs.x_end - reach < ec.domain_lo[0] || rs.x_end + reach > ec.domain_hi[0] || rs.x_start - reach < ec.domain_lo[0] ||
      rs.x_start + reach > ec.domain_hi[0])
    r.fail("x_end", fmt::format("the schedule [{:g}, {:g}] m with the roller's reach {:g} m must stay inside the domain [{:g}, {:g}] m", rs.x_start,
                                rs.x_end, reach, ec.domain_lo[0], ec.domain_hi[0]));
  rs.velocity = r.number_or("velocity", 1.0, 0.0, kInf, "m/s", true);
  rs.passes = static_cast<int>(r.integer_or("passes", 1, 1, 100000));
  rs.roundtrip = r.boolean_or("roundtrip", true);
  rs.settle_time = r.number_or("settle_time", 0.0, 0.0, kInf, "s");
  rs.operating_time = r.number_or("operating_time", 0.0, 0.0, kInf, "s");
  rs.vibrate_while_settling = r.boolean_or("vibrate_while_settling", false);
  rs.vibration_time = r.number_or("vibration_time", 0.0, 0.0, kInf, "s");
  rs.vibration_x = r.number_or("vibration_x", rs.x_start, ec.domain_lo[0] + reach, ec.domain_hi[0] - reach, "m");
  rs.overlap_tolerance = r.number_or("overlap_tolerance", 1e-3, 0.0, kInf, "m");
  rs.start_height = r.has("start_height") ? r.number("start_height", ec.domain_lo[D - 1], ec.domain_hi[D - 1], "m") : -1.0;
  WallSpec drum;
  drum.type = polygon ? WallSpec::Type::polygon : WallSpec::Type::drum;
  if (polygon) {
    const std::vector<double> v = rs.core_vertices();
    drum.nvert = rs.sides;
    for (std::size_t k = 0; k < v.size(); ++k) drum.vert[k] = v[k];
    drum.angle = rs.start_angle;
  }
  drum.material = material_index(r, "material", s.materials);
  drum.radius = rs.radius;
  drum.half_width = rs.half_width;
  drum.point[0] = rs.x_start;
  if (D == 3) drum.point[1] = rs.lane_y;
  drum.point[D - 1] = ec.domain_hi[D - 1] + 10.0 * reach;  // out of reach until the roller is placed
  r.finish();
  if (ec.walls.size() >= static_cast<std::size_t>(kMaxWalls)) r.fail("mass", fmt::format("at most {} walls including the drum", kMaxWalls));
  rs.wall = static_cast<int>(ec.walls.size());
  ec.walls.push_back(drum);
  s.roller = rs;
}

}  // namespace rd::scene_detail
