// dataset_recorder: the topics of a run → a session directory (per-topic CSVs, stream.csv, metadata.yaml).
//   dataset_recorder --params-file config/dataset_recorder.yaml --activate
#include "ddc/core/runtime/run_node.hpp"
#include "ddc/dataset_recorder/dataset_recorder_node.hpp"

int main(int argc, char** argv) {
  return ddc::core::run_node<ddc::dataset_recorder::DatasetRecorderNode>(argc, argv, "dataset_recorder");
}
