# Every run.h5 -> summary.csv (one row per run; numbers exactly as in run.h5).


rule collect:
    input:
        [f"{RESULTS}/{path}/run.h5" for path in RUNS],
    output:
        report(SUMMARY, caption="../report/summary.rst", category="Tables"),
    log:
        f"{RESULTS}/logs/collect.log",
    conda:
        "../envs/isfaa.yaml"
    params:
        campaign=CAMPAIGN_FILE,
        results=lambda wc, output: Path(output[0]).parent,
        python=PYTHON,
        root=ROOT,
    shell:
        "PYTHONPATH={params.root:q} {params.python:q} -m isfaa.campaign collect {params.campaign:q}"
        " --results {params.results:q} --out {output:q} > {log:q} 2>&1"
