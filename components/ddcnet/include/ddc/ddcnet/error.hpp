#pragma once
/// @file Exceptions thrown by ddcnet_core. Every message names the file or parameter, the line
/// where one applies, and the bad value.

#include <stdexcept>

namespace ddc::ddcnet {

/// Base of every ddcnet error.
class DdcNetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A stream CSV that cannot be read or is malformed ("path:line: what").
class StreamError : public DdcNetError {
 public:
  using DdcNetError::DdcNetError;
};

/// A model that is inconsistent, or a model file that is truncated, corrupted or incompatible.
class ModelError : public DdcNetError {
 public:
  using DdcNetError::DdcNetError;
};

/// Training cannot run on the given data or options.
class TrainError : public DdcNetError {
 public:
  using DdcNetError::DdcNetError;
};

}  // namespace ddc::ddcnet
