#pragma once
/// @file A trained DDC-Net: shape, standardization statistics, network parameters (evaluation
/// mode: batch norm with its running statistics) and training metadata. Immutable once built;
/// every constructor validates, so a Model that exists is consistent.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "ddc/ddcnet/error.hpp"
#include "ddc/ddcnet/network.hpp"

namespace ddc::ddcnet {

/// Training-set statistics: network input = (raw − mean) / std, raw output = std · y + mean.
/// Each state input has its own; every command value shares one, every output value one.
struct Standardization {
  Eigen::VectorXd state_mean;  ///< state_dim, physical units of each state input
  Eigen::VectorXd state_std;   ///< state_dim, > 0
  double command_mean = 0;     ///< [deg]
  double command_std = 1;      ///< [deg], > 0
  double output_mean = 0;      ///< [km/h]
  double output_std = 1;       ///< [km/h], > 0
  bool operator==(const Standardization& other) const;
};

/// Where a model came from.
struct TrainingMetadata {
  std::string dataset_id;  ///< e.g. file name and content hash of the stream CSV
  std::uint64_t seed = 0;
  int epochs = 0;        ///< epochs run
  int best_epoch = 0;    ///< 1-based epoch whose parameters the model holds (0: untrained)
  double test_loss = 0;  ///< that epoch's test MSE, in standardized output units
  int train_windows = 0;
  int test_windows = 0;
  int batch_size = 0;
  double learning_rate = 0;
  std::string created_utc;  ///< passed in by the caller (the core reads no clock), may be empty
  bool operator==(const TrainingMetadata&) const = default;
};

class Model {
 public:
  /// Validates every size against `shape`, that all values are finite and that every std is
  /// > 0; throws ModelError naming what is wrong.
  Model(NetworkShape shape, Standardization standardization, std::vector<LayerParams> layers,
        TrainingMetadata metadata = {});

  const NetworkShape& shape() const { return shape_; }
  const Standardization& standardization() const { return standardization_; }
  const std::vector<LayerParams>& layers() const { return layers_; }
  const TrainingMetadata& metadata() const { return metadata_; }

  /// Standardizes raw inputs (input_size × m, physical units) for the network.
  Eigen::MatrixXd standardize_inputs(const Eigen::MatrixXd& raw) const;
  /// Standardizes raw outputs (output_size × m, km/h), e.g. training targets.
  Eigen::MatrixXd standardize_outputs(const Eigen::MatrixXd& raw) const;

  /// Evaluation-mode prediction in double, batch norm unfolded. inputs: input_size × m in
  /// physical units (state, then commands in deg); returns output_size × m in km/h, always
  /// absolute speeds (a kDelta model adds the velocity input, row 0, back).
  Eigen::MatrixXd predict(const Eigen::MatrixXd& inputs) const;

  /// One window: state (state_dim) and commands (horizon·command_dim, deg) → speeds [km/h].
  std::vector<double> predict(std::span<const double> state,
                              std::span<const double> commands_deg) const;

  /// Bit-for-bit equality of every field.
  bool operator==(const Model& other) const;

 private:
  NetworkShape shape_;
  Standardization standardization_;
  std::vector<LayerParams> layers_;
  TrainingMetadata metadata_;
};

/// What the network is trained to output for absolute speed targets: speeds_kmh itself, or
/// for an OutputMode::kDelta shape speeds_kmh − inputs.row(0) (the velocity v_t of each
/// window). inputs: input_size × m, speeds_kmh: output_size × m. The inverse of the add-back
/// in Model::predict and FoldedNetwork::forward.
Eigen::MatrixXd network_targets(const NetworkShape& shape, const Eigen::MatrixXd& inputs,
                                const Eigen::MatrixXd& speeds_kmh);

/// Writes the model file atomically: a temporary file in the same directory, fsync, rename
/// over `path`, fsync of the directory. Throws ModelError naming the path on failure.
void save_model(const Model& model, const std::string& path);

/// Reads a model file. Throws ModelError "path: reason" when the file is missing, truncated,
/// corrupted (checksum), of another format version or inconsistent with its own shape.
Model load_model(const std::string& path);

/// Writes @p bytes to @p path atomically: a temporary file in the same directory, fsync,
/// rename over @p path, fsync of the directory — a reader sees the old file or the whole new
/// one. save_model and save_ensemble write through it. Throws ModelError naming the path.
void write_file_atomically(std::string_view bytes, const std::string& path);

/// The model file's bytes (format below), e.g. to send a model over DDS.
///
/// Little endian: magic "DDCNETMD", u32 version, u64 payload size, payload, u64 FNV-1a 64 of
/// every byte before it. Payload: shape, standardization, layers (each: rows, cols, batch norm
/// flag, W column-major, bias, [γ, running mean, running var]), metadata.
/// Version 2 adds, right after the shape's hidden widths: i32 state_layout.past_commands,
/// i32 state_layout.past_speeds, u8 output_mode. A model with the paper's state layout and
/// absolute outputs is written as version 1 (byte for byte as before, so older readers still
/// load it); both versions are read.
std::string serialize_model(const Model& model);

/// Parses serialize_model's bytes; `source_name` (file path, topic) prefixes every error.
Model deserialize_model(std::string_view bytes, std::string_view source_name);

/// FNV-1a 64 of `bytes` (the model file's checksum; also handy as a dataset id).
std::uint64_t fnv1a64(std::string_view bytes);

}  // namespace ddc::ddcnet
