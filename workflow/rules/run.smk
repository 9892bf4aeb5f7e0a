# One job per run: the equivalent single `isfaa run` (exit 0 also for unstable/unconverged
# runs, which are results; non-zero only for crashes and bad input).


rule run:
    output:
        f"{RESULTS}/{{run}}/run.h5",
    log:
        f"{RESULTS}/{{run}}/isfaa.log",
    wildcard_constraints:
        run=r"scene~[^/]+(/[^/~]+~[^/]+)*",
    conda:
        "../envs/isfaa.yaml"
    params:
        scene=lambda wc: RUNS[wc.run].scene,
        sets=lambda wc: RUNS[wc.run].set_args(),
        out=lambda wc: f"{RESULTS}/{wc.run}",
        python=PYTHON,
        root=ROOT,
    threads: lambda wc: RUNS[wc.run].threads
    resources:
        mem_mb=lambda wc: RUNS[wc.run].mem_mb,
        runtime=lambda wc: RUNS[wc.run].runtime,
    shell:
        "PYTHONPATH={params.root:q} {params.python:q} -m isfaa.cli.main run {params.scene} {params.sets}"
        " --out {params.out:q} --threads {threads} --force --quiet > {log:q} 2>&1"
