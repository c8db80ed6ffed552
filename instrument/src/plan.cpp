#include "vmst/instrument/plan.h"

#include <cmath>
#include <numbers>

namespace vmst::instrument {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr std::size_t kMaxActions = 200000;  // a runaway repeat is a mistake, not an experiment

class Expander {
 public:
  Expander(const Protocol& protocol, std::vector<Problem>& problems)
      : protocol_(protocol), problems_(problems) {}

  void steps(const std::vector<Step>& steps) {
    for (const Step& step : steps) {
      if (!step.is_valid) {
        aborted_ = true;
        return;
      }
      if (timeline_.actions.size() > kMaxActions) {
        problem(step.line, "steps", "expands to more than " + std::to_string(kMaxActions) + " actions");
        return;
      }
      std::visit([&](const auto& action) { this->step(action, step.line); }, step.action);
      if (aborted_) return;
    }
  }

  Timeline finish() {
    timeline_.total_time = time_;
    timeline_.final_angle = angle_;
    return std::move(timeline_);
  }

 private:
  void problem(int line, const std::string& field, const std::string& message) {
    problems_.push_back({protocol_.file, line, field, message});
  }

  void add(Action action, int line, double duration) {
    PlannedAction planned{std::move(action), line, time_, duration, angle_, stress_, -1};
    time_ += duration;
    planned.angle = angle_;
    planned.stress = stress_;
    timeline_.actions.push_back(std::move(planned));
  }

  void step(const SetLoad& load, int line) {
    if (load.mode == LoadMode::stress) {
      const Limits& limits = protocol_.limits;
      if (load.target < limits.min_stress || load.target > limits.max_stress) {
        problem(line, "set_load.target",
                format_quantity(load.target, Dimension::stress) + " is outside the instrument's range " +
                    format_quantity(limits.min_stress, Dimension::stress) + " to " +
                    format_quantity(limits.max_stress, Dimension::stress) +
                    " (set limits.min_stress/max_stress to override)");
      }
      const double ramp = std::fabs(load.target - stress_) / load.rate;
      stress_ = load.target;
      is_loaded_ = true;
      add(load, line, ramp + load.settle_time);
    } else {
      if (!is_loaded_)
        problem(line, "set_load.mode", "strain control holds a position; load the sample first");
      add(load, line, 0.0);
    }
  }

  void step(const Hold& hold, int line) { add(hold, line, hold.duration); }

  void move(double to, double velocity, int line, const std::string& field) {
    if (!is_loaded_) {
      problem(line, field, "shear before any set_load: the sample is not under load");
      aborted_ = true;
      return;
    }
    const ShearMove move{angle_, to, velocity};
    angle_ = to;
    add(move, line, std::fabs(move.to - move.from) / velocity);
  }

  void step(const Shear& shear, int line) {
    const double to = shear.is_relative ? angle_ + shear.angle : shear.angle;
    if (std::fabs(to - angle_) < 1e-9) {
      problem(line, "shear.to", "the upper piston is already at " + format_quantity(to, Dimension::angle));
      return;
    }
    move(to, shear.angular_velocity, line, "shear");
  }

  void step(const TorsionSeries& series, int line) {
    for (std::size_t i = 0; i < series.segments.size(); ++i) {
      const TorsionSegment& segment = series.segments[i];
      const std::string field = "torsion_series.segments[" + std::to_string(i) + "]";
      // Whole steps from the current angle to `to` (to within 1e-6 of a step).
      const double count = (segment.to - angle_) / segment.step;
      const double whole = std::round(count);
      if (whole < 1 || std::fabs(count - whole) > 1e-6) {
        char text[160];
        std::snprintf(text, sizeof text, "%g deg is not reached in whole steps of %g deg from %g deg",
                      segment.to / kDeg, segment.step / kDeg, angle_ / kDeg);
        problem(line, field, text);
        aborted_ = true;
        return;
      }
      const double start = angle_;
      for (int k = 1; k <= static_cast<int>(whole); ++k) {
        // From the segment start, so that 19 steps of 0.5 deg end on 9.5 deg exactly.
        move(k == static_cast<int>(whole) ? segment.to : start + k * segment.step, series.angular_velocity,
             line, "torsion_series");
        if (aborted_) return;
        steps(series.after_each);
        if (aborted_) return;
      }
    }
  }

  void step(const Scan& scan, int line) {
    add(scan, line, scan.is_aborted() ? scan.aborted_after : scan.settings.duration());
    if (!scan.is_aborted()) timeline_.actions.back().scan_index = timeline_.scan_count++;  // no tomogram
  }

  void step(const Checkpoint& checkpoint, int line) { add(checkpoint, line, 0.0); }
  void step(const ChangeEffects& change, int line) { add(change, line, 0.0); }
  void step(const Reset& reset, int line) {
    stress_ = 0;
    is_loaded_ = false;
    add(reset, line, 0.0);
  }

  void step(const Repeat& repeat, int /*line*/) {
    for (std::int64_t i = 0; i < repeat.count && !aborted_; ++i) steps(repeat.steps);
  }

  const Protocol& protocol_;
  std::vector<Problem>& problems_;
  Timeline timeline_;
  double time_ = 0, angle_ = 0, stress_ = 0;
  bool is_loaded_ = false;
  bool aborted_ = false;  // stop after the first problem that would repeat in every later step
};

}  // namespace

Timeline expand(const Protocol& protocol, std::vector<Problem>& problems) {
  Expander expander(protocol, problems);
  expander.steps(protocol.steps);
  return expander.finish();
}

const char* action_name(const Action& action) {
  struct Name {
    const char* operator()(const SetLoad&) const { return "set_load"; }
    const char* operator()(const Hold&) const { return "hold"; }
    const char* operator()(const ShearMove&) const { return "shear"; }
    const char* operator()(const Scan&) const { return "scan"; }
    const char* operator()(const Checkpoint&) const { return "checkpoint"; }
    const char* operator()(const ChangeEffects&) const { return "effects"; }
    const char* operator()(const Reset&) const { return "reset"; }
  };
  return std::visit(Name{}, action);
}

}  // namespace vmst::instrument
