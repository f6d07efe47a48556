# The benchmark: a column (or every committed column) on the four paper tables and the RL table, one resumable
# command (sweeps/benchmark.py).
#   python -m sweeps.run benchmark columns=<name>[,<name>...] [profile=cpu|pretrained] [rl=true]
#   make benchmark PROFILE=cpu        # every committed column (the anchors' too) and the RL table: ~14 h here (its dry run prints the estimate)
name: benchmark
kind: benchmark
tables: [table1, table2, table3, table4]   # sweep definitions (a name in sweeps/ or a path, relative to this file)
rl:                                        # the RL table of each profile (kind: rl)
  cpu: rl_table2
  pretrained: rl_table2_pretrained
results: ../docs/results                   # the committed CSVs the new rows are merged with (relative to this file)
times: benchmark_times.yaml                # the documented job times, for the estimate where a CSV has none
