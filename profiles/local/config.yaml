# snakemake --profile profiles/local --config campaign=NAME
cores: 2
rerun-incomplete: true
printshellcmds: true
keep-going: true
latency-wait: 5
