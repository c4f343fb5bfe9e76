# Local runs (picked up automatically: snakemake uses profiles/default next to
# the Snakefile).  Two cores on the reference workstation.
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
# The ILP job selector spends about a quarter of a core while hundreds of jobs are ready
# (config/paper.yaml; seen with py-spy); on two cores the greedy selector is as good.
scheduler: greedy
