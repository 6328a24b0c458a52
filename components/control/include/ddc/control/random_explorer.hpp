#pragma once
/// @file
/// Random (DESIGN §5): the exploration rule that records DDC-Net's training data.

#include <cstdint>
#include <random>
#include <string_view>

#include "ddc/control/controller.hpp"

namespace ddc::control {

/// Random parameters. Names in messages carry the prefix "random.".
struct RandomExplorerParams {
  /// Bounds of the increment δ ~ U[step_min, step_max) [deg] (DESIGN §5: U(−1°, 2°)).
  double step_min_deg = -1.0;
  double step_max_deg = 2.0;
  /// u before the first tick [deg]: the pedal contact angle (not known to control, so a
  /// parameter).
  double initial_deg = 12.0;
  /// Clip limits [deg] (DESIGN §5).
  double u_min_deg = 0.0;
  double u_max_deg = 50.0;
  /// std::mt19937_64 seed.
  std::uint64_t seed = 1;

  /// @throws ControlError naming the field and value.
  void validate() const;
};

/// Each tick: δ ~ U[step_min, step_max); u += δ if v <= v_target else u −= δ; clip to
/// [u_min, u_max]; return u. v_target = ctx.target_kmh[0]; u starts at initial_deg.
/// δ is drawn from std::mt19937_64 with a fixed 53-bit mapping to [0, 1) (not
/// std::uniform_real_distribution), so a seed gives the same sequence bit for bit on every
/// standard library. reset() restores initial_deg and restarts the generator from the seed.
/// ctx.last_command_deg and ctx.time_s are not used.
class RandomExplorer final : public Controller {
 public:
  explicit RandomExplorer(const RandomExplorerParams& params = {});  ///< validates
  std::string_view name() const override { return "random"; }
  void reset() override;
  double step(const ControlContext& ctx) override;

  const RandomExplorerParams& params() const { return params_; }
  /// Sets the command the next increment starts from (clipped to [u_min, u_max]) without
  /// touching the generator, e.g. to release the pedal between exploration episodes.
  void restart_command(double command_deg);

 private:
  RandomExplorerParams params_;
  std::mt19937_64 rng_;
  double command_deg_ = 0;
};

}  // namespace ddc::control
