# snakemake --profile profiles/local --config campaign=NAME
cores: 2
rerun-incomplete: true
# a SIGKILLed snakemake leaves a stale lock; without locking the same command resumes
nolock: true
printshellcmds: true
keep-going: true
latency-wait: 5
