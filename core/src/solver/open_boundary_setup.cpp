#include "solver/open_boundary_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

namespace hydrosph {

namespace {

[[noreturn]] void fail(const std::string& where, const std::string& field, const std::string& what) {
  throw InputError(where + ": " + field + ": " + what);
}

bool active(const CaseConfig& k, int a) { return !(k.dimension == 2 && a == 1); }

// Axis (0..2) and sign of a direction that is one of +-e_x, +-e_y, +-e_z; -1 otherwise.
int unit_axis(const double* d, float& sign) {
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) continue;
    if (axis >= 0 || std::abs(std::abs(d[a]) - 1) > 1e-12) return -1;
    axis = a;
    sign = d[a] > 0 ? 1.f : -1.f;
  }
  return axis;
}

void check_box(const Case& c, const std::string& w, const std::string& group, const std::string& name,
               const double* lo, const double* hi) {
  const CaseConfig& k = c.config;
  for (int a = 0; a < 3; ++a) {
    if (!active(k, a)) continue;
    std::ostringstream m;
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(hi[a] > lo[a])) {
      m << "'" << name << "': expected finite box_min < box_max along axis " << a << ", got [" << lo[a] << ", "
        << hi[a] << "]";
      fail(w, group + "/box_min, box_max", m.str());
    }
    if (lo[a] < k.domain_min[a] || hi[a] > k.domain_max[a]) {
      m << "'" << name << "': the box [" << lo[a] << ", " << hi[a] << "] along axis " << a
        << " is not inside the domain [" << k.domain_min[a] << ", " << k.domain_max[a] << "]";
      fail(w, group + "/box_min, box_max", m.str());
    }
  }
}

bool boxes_overlap(const CaseConfig& k, const double* alo, const double* ahi, const double* blo, const double* bhi) {
  for (int a = 0; a < 3; ++a)
    if (active(k, a) && (ahi[a] <= blo[a] || bhi[a] <= alo[a])) return false;
  return true;
}

double norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Integral over [0, t_end] of u(t) . d for inlet k: exact for the piecewise-linear law
// (trapezoids between the breakpoints).
double inflow_length(const Case& c, size_t k) {
  const CaseInlets& in = c.inlets;
  std::vector<double> t = {0.0, c.config.t_end};
  const size_t r0 = in.first_row(k);
  for (long long r = 0; r < in.table_rows[k]; ++r) {
    const double tr = in.table[4 * (r0 + r)];
    if (tr > 0 && tr < c.config.t_end) t.push_back(tr);
  }
  std::sort(t.begin(), t.end());
  auto ud = [&](double tt) {
    double u[3];
    inlet_velocity(in, k, tt, u);
    return std::max(0.0, dot3(u, &in.direction[3 * k]));
  };
  double s = 0;
  for (size_t q = 0; q + 1 < t.size(); ++q) s += 0.5 * (ud(t[q]) + ud(t[q + 1])) * (t[q + 1] - t[q]);
  return s;
}

}  // namespace

void inlet_velocity(const CaseInlets& in, size_t k, double t, double u[3]) {
  const size_t r0 = in.first_row(k), nr = size_t(in.table_rows[k]);
  const double* tab = &in.table[4 * r0];
  size_t r = 0;
  while (r + 1 < nr && tab[4 * (r + 1)] <= t) ++r;
  if (r + 1 >= nr || t <= tab[0]) {
    const size_t q = t <= tab[0] ? 0 : nr - 1;
    for (int c = 0; c < 3; ++c) u[c] = tab[4 * q + 1 + c];
    return;
  }
  const double f = (t - tab[4 * r]) / (tab[4 * (r + 1)] - tab[4 * r]);
  for (int c = 0; c < 3; ++c) u[c] = (1 - f) * tab[4 * r + 1 + c] + f * tab[4 * (r + 1) + 1 + c];
}

void validate_open_boundaries(const Case& c, const std::string& w) {
  const CaseConfig& k = c.config;
  const CaseInlets& in = c.inlets;
  const CaseOutlets& out = c.outlets;
  if (in.size() > size_t(kMaxInlets))
    fail(w, "/inlets/name", "at most " + std::to_string(kMaxInlets) + " inlets are supported, got " +
                                std::to_string(in.size()));
  if (out.size() > size_t(kMaxOutlets))
    fail(w, "/outlets/name", "at most " + std::to_string(kMaxOutlets) + " outlets are supported, got " +
                                 std::to_string(out.size()));
  std::set<std::string> names;
  for (size_t q = 0; q < in.size(); ++q) {
    const std::string& nm = in.names[q];
    if (nm.empty()) fail(w, "/inlets/name", "row " + std::to_string(q) + ": empty inlet name");
    if (!names.insert(nm).second) fail(w, "/inlets/name", "duplicate name '" + nm + "'");
    const double* lo = &in.box_min[3 * q];
    const double* hi = &in.box_max[3 * q];
    check_box(c, w, "/inlets", nm, lo, hi);
    float sign = 1;
    const int axis = unit_axis(&in.direction[3 * q], sign);
    if (axis < 0 || !active(k, axis))
      fail(w, "/inlets/direction",
           "'" + nm + "': expected one of (+-1, 0, 0), (0, +-1, 0), (0, 0, +-1)" +
               (k.dimension == 2 ? std::string(" without a y component (2D)") : std::string()));
    if (k.periodic[axis])
      fail(w, "/inlets/direction", "'" + nm + "': the flow direction lies along periodic axis " +
                                       std::to_string(axis) + " (an inlet would feed its own outflow)");
    const double half = 0.5 * (hi[axis] - lo[axis]);
    if (half < 2 * k.h) {
      std::ostringstream m;
      m << "'" << nm << "': each half of the zone must be at least the kernel support 2h = " << 2 * k.h
        << " m long along the flow direction; the box is " << 2 * half << " m long (make it >= " << 4 * k.h
        << " m)";
      fail(w, "/inlets/box_min, box_max", m.str());
    }
    for (int a = 0; a < 3; ++a) {
      const int v = in.imposed[3 * q + a];
      if (v != 0 && v != 1) fail(w, "/inlets/imposed", "'" + nm + "': expected 0 (free) or 1 (imposed) per component");
    }
    const size_t r0 = in.first_row(q);
    for (long long r = 0; r < in.table_rows[q]; ++r) {
      const double* row = &in.table[4 * (r0 + size_t(r))];
      const std::string at = "'" + nm + "' row " + std::to_string(r) + ": ";
      for (int col = 0; col < 4; ++col)
        if (!std::isfinite(row[col])) fail(w, "/inlets/table", at + "not finite");
      if (r > 0 && !(row[0] > row[-4]))
        fail(w, "/inlets/table", at + "time must increase strictly within an inlet");
      if (k.dimension == 2 && row[2] != 0) fail(w, "/inlets/table", at + "a 2D case needs u_y = 0");
      if (dot3(row + 1, &in.direction[3 * q]) < 0)
        fail(w, "/inlets/table", at + "the velocity points against the inlet's direction (u . direction < 0)");
    }
  }
  for (size_t q = 0; q < out.size(); ++q) {
    const std::string& nm = out.names[q];
    if (nm.empty()) fail(w, "/outlets/name", "row " + std::to_string(q) + ": empty outlet name");
    if (!names.insert(nm).second) fail(w, "/outlets/name", "duplicate name '" + nm + "' (inlets and outlets share names)");
    check_box(c, w, "/outlets", nm, &out.box_min[3 * q], &out.box_max[3 * q]);
  }
  // zones may not overlap: a particle belongs to at most one
  const size_t ni = in.size(), nz = ni + out.size();
  auto lo_of = [&](size_t z) { return z < ni ? &in.box_min[3 * z] : &out.box_min[3 * (z - ni)]; };
  auto hi_of = [&](size_t z) { return z < ni ? &in.box_max[3 * z] : &out.box_max[3 * (z - ni)]; };
  auto name_of = [&](size_t z) { return z < ni ? in.names[z] : out.names[z - ni]; };
  for (size_t a = 0; a < nz; ++a)
    for (size_t b = a + 1; b < nz; ++b)
      if (boxes_overlap(k, lo_of(a), hi_of(a), lo_of(b), hi_of(b)))
        fail(w, b < ni ? "/inlets/box_min, box_max" : "/outlets/box_min, box_max",
             "zones '" + name_of(a) + "' and '" + name_of(b) + "' overlap (a particle may belong to one zone only)");
  // every generation half starts with fluid in it (docs/formats.md)
  const OpenBoundaryZones zones0 = make_open_boundary_zones(c, 0);
  for (size_t q = 0; q < ni; ++q) {
    const InletZone& z = zones0.inlet[q];
    bool any = false;
    const CaseParticles& p = c.particles;
    for (size_t i = 0; i < p.size() && !any; ++i) {
      if (p.kind[i] != kFluid) continue;
      double s;
      const double3v x{p.position[3 * i], p.position[3 * i + 1], p.position[3 * i + 2]};
      any = inlet_coordinate(z, x, s) && s < 0;
    }
    if (!any)
      fail(w, "/inlets", "'" + in.names[q] + "': no fluid particle in the generation half (the upstream half "
                         "of the box along direction): fill it with water up to the inflow level");
    // The generation half moves rigidly: a wall within the support upstream of it would
    // see the fluid pull away (its density falls without bound, the pressure cannot push
    // back against the imposed velocity). Nothing may lie there.
    InletZone up = z;
    up.mid = z.mid - double(z.sign) * 2 * z.half;  // the box shifted one length upstream
    for (size_t i = 0; i < p.size(); ++i) {
      if (p.kind[i] == kFluid) continue;
      double s;
      const double3v x{p.position[3 * i], p.position[3 * i + 1], p.position[3 * i + 2]};
      if (inlet_coordinate(up, x, s) && s > 1.0 - 2 * k.h / z.half) {
        std::ostringstream m;
        m << "'" << in.names[q] << "': boundary particle (row " << i << ") at (" << x.x << ", " << x.y << ", " << x.z
          << ") lies within 2h = " << 2 * k.h
          << " m upstream of the generation half; the inlet's upstream face must be open (move the wall "
             "back or the zone forward)";
        fail(w, "/inlets/box_min, box_max", m.str());
      }
    }
  }
  const CaseProbes& pr = c.probes;
  for (size_t q = 0; q < pr.sections(); ++q) {
    const std::string at = "'" + pr.section_names[q] + "': ";
    const double* o = &pr.section_origin[3 * q];
    const double* eu = &pr.section_edge_u[3 * q];
    const double* ev = &pr.section_edge_v[3 * q];
    const double* n = &pr.section_normal[3 * q];
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(o[a]) || !std::isfinite(eu[a]) || !std::isfinite(ev[a]) || !std::isfinite(n[a]))
        fail(w, "/probes/sections", at + "origin, edge_u, edge_v and normal must be finite");
    if (std::abs(norm3(n) - 1) > 1e-6) fail(w, "/probes/sections/normal", at + "expected a unit vector (|n| = 1 within 1e-6)");
    if (!(norm3(eu) > 0)) fail(w, "/probes/sections/edge_u", at + "expected a non-zero edge");
    if (std::abs(dot3(n, eu)) > 1e-6 * norm3(eu))
      fail(w, "/probes/sections/normal", at + "expected perpendicular to edge_u (within 1e-6)");
    if (k.dimension == 3) {
      if (!(norm3(ev) > 0)) fail(w, "/probes/sections/edge_v", at + "expected a non-zero edge");
      if (std::abs(dot3(n, ev)) > 1e-6 * norm3(ev))
        fail(w, "/probes/sections/normal", at + "expected perpendicular to edge_v (within 1e-6)");
    } else if (o[1] != 0 || eu[1] != 0 || n[1] != 0) {
      fail(w, "/probes/sections", at + "a 2D case lies in the x-z plane: origin, edge_u and normal need y = 0");
    }
  }
  if (k.capacity > 0 && size_t(k.capacity) < c.particles.size())
    fail(w, "/config attribute 'capacity'", "expected at least the case's " + std::to_string(c.particles.size()) +
                                                " particles, got " + std::to_string(k.capacity));
  if (derived_capacity(c) >= 0x7fffffffu)
    fail(w, "/config attribute 'capacity'", "more than 2^31 particles are not supported (derived or given: " +
                                                std::to_string(derived_capacity(c)) + ")");
}

size_t derived_capacity(const Case& c) {
  const CaseConfig& k = c.config;
  if (k.capacity > 0) return size_t(k.capacity);
  double extra = 0;
  for (size_t q = 0; q < c.inlets.size(); ++q) {
    float sign = 1;
    const int axis = unit_axis(&c.inlets.direction[3 * q], sign);
    if (axis < 0) continue;  // refused by validate_open_boundaries
    double area = 1;
    for (int a = 0; a < 3; ++a)
      if (a != axis && active(k, a)) area *= c.inlets.box_max[3 * q + a] - c.inlets.box_min[3 * q + a];
    extra += std::ceil(1.1 * area * inflow_length(c, q) / std::pow(k.dp, k.dimension));
  }
  return c.particles.size() + size_t(std::min(extra, 4.0e9));
}

OpenBoundaryZones make_open_boundary_zones(const Case& c, double t) {
  const CaseConfig& k = c.config;
  const double inf = std::numeric_limits<double>::infinity();
  OpenBoundaryZones zs;
  zs.ninlets = int(std::min<size_t>(c.inlets.size(), kMaxInlets));
  zs.noutlets = int(std::min<size_t>(c.outlets.size(), kMaxOutlets));
  for (int q = 0; q < zs.ninlets; ++q) {
    InletZone& z = zs.inlet[q];
    for (int a = 0; a < 3; ++a) {
      z.lo[a] = active(k, a) ? c.inlets.box_min[3 * q + a] : -inf;
      z.hi[a] = active(k, a) ? c.inlets.box_max[3 * q + a] : inf;
      z.imposed[a] = active(k, a) ? c.inlets.imposed[3 * q + a] : 0;
    }
    z.axis = std::max(0, unit_axis(&c.inlets.direction[3 * q], z.sign));
    z.mid = 0.5 * (z.lo[z.axis] + z.hi[z.axis]);
    z.half = 0.5 * (z.hi[z.axis] - z.lo[z.axis]);
    double u[3];
    inlet_velocity(c.inlets, size_t(q), t, u);
    for (int a = 0; a < 3; ++a) z.u[a] = float(u[a]);
  }
  for (int q = 0; q < zs.noutlets; ++q)
    for (int a = 0; a < 3; ++a) {
      zs.outlet[q].lo[a] = active(k, a) ? c.outlets.box_min[3 * q + a] : -inf;
      zs.outlet[q].hi[a] = active(k, a) ? c.outlets.box_max[3 * q + a] : inf;
    }
  return zs;
}

std::vector<SectionRect> make_sections(const Case& c) {
  const CaseProbes& p = c.probes;
  const bool d2 = c.config.dimension == 2;
  std::vector<SectionRect> v;
  auto add = [&](const double* o, const double* eu, const double* ev, const double* n) {
    SectionRect r{};
    for (int a = 0; a < 3; ++a) {
      r.o[a] = o[a];
      r.eu[a] = eu[a];
      r.ev[a] = d2 ? 0.0 : ev[a];
      r.n[a] = n[a];
    }
    r.inv_uu = 1.0 / dot3(eu, eu);
    r.inv_vv = d2 ? 0.0 : 1.0 / dot3(ev, ev);
    r.two_d = d2;
    v.push_back(r);
  };
  for (size_t q = 0; q < p.sections(); ++q)
    add(&p.section_origin[3 * q], &p.section_edge_u[3 * q], &p.section_edge_v[3 * q], &p.section_normal[3 * q]);
  for (size_t q = 0; q < c.inlets.size(); ++q) {
    float sign = 1;
    const int axis = std::max(0, unit_axis(&c.inlets.direction[3 * q], sign));
    const double* lo = &c.inlets.box_min[3 * q];
    const double* hi = &c.inlets.box_max[3 * q];
    double o[3] = {lo[0], d2 ? 0.0 : lo[1], lo[2]}, n[3] = {0, 0, 0}, eu[3] = {0, 0, 0}, ev[3] = {0, 0, 0};
    o[axis] = sign > 0 ? hi[axis] : lo[axis];
    n[axis] = sign;
    // the two transverse edges (in 2D the one active transverse axis is edge u)
    int t[2], m = 0;
    for (int a = 0; a < 3; ++a)
      if (a != axis && !(d2 && a == 1)) t[m++] = a;
    eu[t[0]] = hi[t[0]] - lo[t[0]];
    if (m > 1) ev[t[1]] = hi[t[1]] - lo[t[1]];
    add(o, eu, ev, n);
  }
  return v;
}

}  // namespace hydrosph
