// The short straw scenario the dem_core tests share: a 6 mm straw on a simple cubic lattice with
// weak bonds, so that the blade cuts it in a few thousand steps.
#pragma once

#include <fmt/format.h>

#include <string>

namespace dem_test {

/// The scenario's TOML text with its thread count and blade travel (as TOML values, e.g. "2.0").
/// Example: `dem::parse_scenario(dem_test::short_straw("1", "2.0"), "test.toml")`.
inline std::string short_straw(const std::string& threads, const std::string& travel_mm) {
    return fmt::format(R"([simulation]
time_step_safety = 0.5
local_damping = 0.2
speed_scale = 1000
threads = {threads}

[[materials]]
name = "straw"
density_kg_m3 = 227
shear_modulus_Pa = 1e6
poisson_ratio = 0.4

[[materials]]
name = "steel"
density_kg_m3 = 7800
shear_modulus_Pa = 7.9e10
poisson_ratio = 0.3

[[pairs]]
materials = ["straw", "steel"]
restitution = 0.33
static_friction = 0.71

[particles]
generator = "hollow_cylinder"
packing = "sc"
material = "straw"
radius_mm = 0.35
contact_radius_mm = 0.42
outer_diameter_mm = 3.98
inner_diameter_mm = 1.98
length_mm = 6

[bonds]
normal_stiffness_N_m3 = 3e10
tangential_stiffness_N_m3 = 3e10
critical_normal_stress_Pa = 3e5
critical_tangential_stress_Pa = 3e5
radius_mm = 0.4

[clamps]
axis = "z"
length_mm = 1.0

[[walls]]
name = "blade"
type = "box"
material = "steel"
center_mm = [4.0, 0.0, 3.0]
half_extents_mm = [2.0, 4.0, 0.5]
velocity_mm_min = [-240.0, 0.0, 0.0]
touch_particles = true
measure = true

[stop]
travel_mm = {travel_mm}

[output]
curve_every_steps = 20
)",
                       fmt::arg("threads", threads), fmt::arg("travel_mm", travel_mm));
}

}  // namespace dem_test
