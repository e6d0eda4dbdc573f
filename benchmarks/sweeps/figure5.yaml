# The paper's Figure 5 at the size of a shared 2-core machine: coverage, translation and
# search failures of the four variants, with LAMA and A* with h_max, by cell GS_A.
# The paper: GS 8-15, 1800 s and 12 GB per task on a cluster. Run it with
#   inchworm sweep benchmarks/sweeps/figure5.yaml -o benchmarks/results/figure5
name: figure5
seed: 1
cells: [[8, 8], [10, 5], [10, 10], [12, 12]]   # [GS, robots]: the paper's GS8_A8, GS10_A5 ...
variants: [caco, ncaco, canco, ncanco]
planners: [fd]
searches: [lama, astar-hmax]
via: [pddl]                 # through Fast Downward's translator, as the paper's Figure 5
packs: [paper]
goal: reach-floor           # a random target on the floor of the far half of the room
instances: 2
limits: {time: 30, memory: 4000}   # wall-clock seconds and MB per task
