# The paper's Figure 6: CaCo through the direct FDR writer (no translator), 100 robots,
# LAMA, coverage as the room grows. The paper: GS up to 30, 1800 s and 12 GB per task.
#   inchworm sweep benchmarks/sweeps/figure6.yaml -o benchmarks/results/figure6
name: figure6
seed: 1
grid: [10, 15, 20, 25, 30, 35, 40, 45, 50]
robots: [100]
variants: [caco]
planners: [fd]
searches: [lama]
via: [fdr]
packs: [paper]
goal: reach-floor
instances: 5
limits: {time: 60, memory: 4000}
