// JSON output of predictions. Written by hand (the project has no JSON library); NaN and inf
// print as null, so "absent" reads the same everywhere.
#include <cstdio>
#include <sstream>

#include "chute/continuum/prediction.hpp"

namespace chute::continuum {

void write_json(std::ostream& os, const Prediction& p, int indent) {
  const std::string pad(indent + 2, ' '), end(indent, ' ');
  auto num = [&](const char* k, double v) {
    os << pad << json_string(k) << ": " << json_number(v) << ",\n";
  };
  os << "{\n";
  os << pad << "\"status\": " << json_string(to_string(p.status)) << ",\n";
  os << pad << "\"model\": " << json_string(p.model) << ",\n";
  num("holdup", p.scene.holdup);
  num("angle_deg", deg(p.scene.theta));
  if (p.scene.has_walls())
    num("width", p.scene.width);
  else
    os << pad << "\"width\": \"periodic\",\n";
  num("V_L", p.V_L);
  num("V_b", p.V_b);
  num("V_w", p.V_w);
  num("Fr_b", p.Fr_b);
  num("Fr_w", p.Fr_w);
  num("mu_b", p.mu_b);
  num("mu_w", p.mu_w);
  num("lambda", p.lambda);
  num("relaxation_time", p.relaxation_time);
  num("balance_residual", p.balance_residual);
  if (p.status == Status::runaway) num("limiting_angle_deg", deg(p.limiting_angle));
  num("V_L_cvode", p.V_L_cvode);
  num("V_L_kinsol", p.V_L_kinsol);
  num("t_end", p.t_end);
  os << pad << "\"steps\": " << p.steps << ",\n";
  if (!p.y.empty()) {
    os << pad << "\"profile\": {\"y\": [";
    for (size_t i = 0; i < p.y.size(); ++i) os << (i ? ", " : "") << json_number(p.y[i]);
    os << "], \"vx_y\": [";
    for (size_t i = 0; i < p.vx_y.size(); ++i) os << (i ? ", " : "") << json_number(p.vx_y[i]);
    os << "]},\n";
  }
  os << pad << "\"notes\": [";
  for (size_t i = 0; i < p.notes.size(); ++i) os << (i ? ", " : "") << json_string(p.notes[i]);
  os << "]\n" << end << "}";
}

} // namespace chute::continuum
