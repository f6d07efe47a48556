# Job wall times as docs/results wrote them down before the collectors wrote a `wall_time_s` row per job (issue 39):
# what `python -m sweeps.run benchmark` estimates from where a committed CSV has no such rows. Every number is the
# page's, and `text` is how the page writes it (tests/test_benchmark.py finds each `text` in its `page`). All were
# measured with two jobs at a time on the project's 2-core CPU machine; the pretrained profile's times are written
# in prose only (docs/results/pretrained.md), not here: its estimate says "unknown" until wall_time_s rows exist.
#
# tables: a whole table sweep (`sweep_s`, its jobs being those of the committed `file`: columns x seeds, `parallel`
#   at a time), so a job of it is sweep_s * parallel / jobs on average.
# columns: the wall time of one job of these columns, [low, high] (the estimate takes their mean); a later entry of
#   the same (profile, table, column) wins: the last ones are the whole benchmark's own measured means
#   (docs/results/benchmark-cpu.md), for the columns whose older documented time was far off.
# rl: the RL table's stage 2 (`sweep_s` for `jobs` jobs, `parallel` at a time), or per job of `columns`.
# machines: where each page's times were measured, as the page says it (`text`, found in the page by the same test;
#   `said` is how the estimate names it), or "not recorded": the estimate prints them beside this machine.
machines:
  - {page: docs/results/2026-12-14-cpu-tables-run.md, text: "on this AMX CPU",
     said: "a CPU with AMX-BF16 (precision auto: bf16-mixed)"}
  - {page: docs/results/benchmark-cpu.md, text: "an AMD EPYC with no native bf16",
     said: "AMD EPYC, 2 cores, no native bf16 (32-true)"}
  - {page: docs/results/anchors.md, said: "a machine not recorded"}
  - {page: docs/rl.md, said: "a machine not recorded"}
tables:
  - {profile: cpu, table: 1, file: table1-cpu.csv, sweep_s: 561, parallel: 2, text: "561 s",
     page: docs/results/2026-12-14-cpu-tables-run.md}
  - {profile: cpu, table: 2, file: table2-cpu.csv, sweep_s: 1001, parallel: 2, text: "1 001 s",
     page: docs/results/2026-12-14-cpu-tables-run.md}
  - {profile: cpu, table: 3, file: table3-cpu.csv, sweep_s: 1366, parallel: 2, text: "1 366 s",
     page: docs/results/2026-12-14-cpu-tables-run.md}
  - {profile: cpu, table: 4, file: table4-cpu.csv, sweep_s: 4809, parallel: 2, text: "2 875 s + 1 934 s",
     page: docs/results/2026-12-14-cpu-tables-run.md}
columns:
  - {profile: cpu, table: 1, columns: [inverse, forward_inverse, reward_inverse], job_s: [60, 101], text: "60–101 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 2, columns: [inverse, forward_inverse, reward_inverse], job_s: [157, 191], text: "157–191 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 3, columns: [inverse, forward_inverse, reward_inverse], job_s: [243, 286], text: "243–286 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 1, columns: [vae], job_s: [431, 886], text: "431–886 s", page: docs/results/anchors.md}
  - {profile: cpu, table: 2, columns: [vae], job_s: [325, 367], text: "325–367 s", page: docs/results/anchors.md}
  - {profile: cpu, table: 3, columns: [vae], job_s: [430, 434], text: "430–434 s", page: docs/results/anchors.md}
  - {profile: cpu, table: 1, columns: [split_ae_inverse_reward], job_s: [56, 62], text: "56–62 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 2, columns: [split_ae_inverse_reward], job_s: [203, 258], text: "203–258 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 3, columns: [split_ae_inverse_reward], job_s: [245, 307], text: "245–307 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 1, columns: [priors5_inverse], job_s: [46, 52], text: "46–52 s", page: docs/results/anchors.md}
  - {profile: cpu, table: 2, columns: [priors5_inverse], job_s: [212, 225], text: "212–225 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 3, columns: [priors5_inverse], job_s: [221, 274], text: "221–274 s",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 4, columns: [inverse, forward_inverse, reward_inverse, split_ae_inverse_reward,
                                       priors5_inverse], job_s: [473, 773], text: "473–773 s a job",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 4, columns: [vae], job_s: [842, 972], text: "842–972 s for the VAE",
     page: docs/results/anchors.md}
  - {profile: cpu, table: 1, columns: [autoencoder], job_s: [360, 360], text: "| autoencoder | 360 s |",
     page: docs/results/benchmark-cpu.md}
  - {profile: cpu, table: 1, columns: [vae], job_s: [323, 323], text: "| vae | 323 s |",
     page: docs/results/benchmark-cpu.md}
  - {profile: cpu, table: 2, columns: [autoencoder], job_s: [319, 319], text: "| autoencoder | 319 s |",
     page: docs/results/benchmark-cpu.md}
  - {profile: cpu, table: 2, columns: [vae], job_s: [260, 260], text: "| vae_srlzoo, vae | 267 s, 260 s |",
     page: docs/results/benchmark-cpu.md}
  - {profile: cpu, table: 3, columns: [autoencoder], job_s: [312, 312], text: "| autoencoder | 312 s |",
     page: docs/results/benchmark-cpu.md}
  - {profile: cpu, table: 3, columns: [vae], job_s: [295, 295], text: "| vae, vae_srlzoo | 295 s, 288 s |",
     page: docs/results/benchmark-cpu.md}
rl:
  - {profile: cpu, sweep_s: 7129, jobs: 15, parallel: 2, text: "stage 2 took 7 129 s (15 jobs)", page: docs/rl.md}
  - {profile: cpu, columns: [inverse, forward_inverse, reward_inverse, vae, split_ae_inverse_reward, priors5_inverse],
     job_s: [1075, 1285], text: "1 075–1 285 s per job", page: docs/results/anchors.md}
