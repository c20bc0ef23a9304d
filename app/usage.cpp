// The overview of every command; `auvtune CMD --help` gives one command's flags in full.
#include "commands.hpp"

namespace auvtune::app {

const char* usage_text() {
  return "usage:\n"
         "  auvtune run --scenario NAME|FILE [--controller pid|adaptive] [--set PATH=JSON]...\n"
         "              [--csv FILE] [--json FILE] [--every N] [--mcap FILE [--mcap-compression zstd|none]]\n"
         "              [--config-dir DIR]\n"
         "  auvtune compare --scenario NAME|FILE [--set PATH=JSON]... [--json FILE]\n"
         "  auvtune sweep run SPEC --out DIR [--jobs N] [--force] [--config-dir DIR]\n"
         "  auvtune sweep plan SPEC --shards N --out DIR [--force] [--config-dir DIR]\n"
         "  auvtune sweep run-shard DIR [--shard K] [--jobs N]   (K from SLURM_ARRAY_TASK_ID if absent)\n"
         "  auvtune sweep merge DIR\n"
         "  auvtune sweep slurm SPEC --shards N --out DIR [--partition P] [--time T] [--cpus-per-task C]\n"
         "                      [--force] [--config-dir DIR]\n"
         "  auvtune tune SPEC --out DIR [--jobs N] [--config-dir DIR]   (rerun to resume)\n"
         "  auvtune analyze --scenario NAME|FILE [--controller pid|adaptive] [--at T | --attitude-deg R,P,Y\n"
         "                  [--speed U]] [--theta live|frozen] [--fr-hz F,...] [--fr-amplitude NM]\n"
         "                  [--no-sim] [--set PATH=JSON]... [--json FILE] [--out DIR]\n"
         "  auvtune snapshot --scenario NAME|FILE [--controller pid|adaptive] [--t SECONDS]...\n"
         "                   [--camera iso|side|top|chase] [--size WxH] [--set PATH=JSON]... --out DIR\n"
         "  auvtune report --scenario NAME|FILE [--controllers pid,adaptive] [--camera C]\n"
         "                 [--set PATH=JSON]... [--tune TUNE_DIR] --out DIR\n"
         "  auvtune serve [--host ADDR] [--port N] [--data DIR] [--scenario NAME|FILE]\n"
         "                [--allow-host NAME]... [--allow-origin ORIGIN]... [--stream-rate HZ]\n"
         "                [--foxglove-rate TOPIC=HZ]...\n"
         "                [--workers N] [--web DIR] [--max-steps N] [--max-rows N]\n"
         "                [--max-data-bytes N] [--max-schedule-rows N] [--max-connections N]\n"
         "                [--max-connections-per-address N] [--request-timeout S] [--auth-timeout S]\n"
         "  auvtune CMD --help   one command's flags\n"
         "  auvtune --version    the version and the commit it was built from\n"
         "exit codes: 0 ok, 2 bad input, 3 the run diverged (partial results written), 1 anything else\n";
}

}  // namespace auvtune::app
