# Local runs (picked up automatically: snakemake uses profiles/default next to
# the Snakefile).  Two cores on the reference workstation.
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
show-failed-logs: true
