// Host side of the pseudo-inlets, outlets and flow-rate sections: the rules of a valid
// /inlets, /outlets and /probes/sections (docs/formats.md), the velocity law u(t), and
// the device records of physics/pseudo_open_boundaries_baw2016.h and flow_rate_section.h.
#pragma once

#include <string>
#include <vector>

#include "hydrosph/case.h"
#include "physics/flow_rate_section.h"
#include "physics/pseudo_open_boundaries_baw2016.h"

namespace hydrosph {

void validate_open_boundaries(const Case& c, const std::string& where);

// u(t) of inlet k: linear in t between the table rows, constant outside them.
void inlet_velocity(const CaseInlets& in, size_t k, double t, double u[3]);

// The zones with the inlet velocities at time t.
OpenBoundaryZones make_open_boundary_zones(const Case& c, double t);

// The case's flow-rate sections, then one per inlet over its downstream face.
std::vector<SectionRect> make_sections(const Case& c);

}  // namespace hydrosph
