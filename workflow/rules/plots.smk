# Figures from summary.csv (energy histories from the runs' time series).


rule plots:
    input:
        summary=SUMMARY,
        runs=[f"{RESULTS}/{path}/run.h5" for path in RUNS],
    output:
        front=report(PLOTS["front"], caption="../report/front.rst", category="Figures"),
        stability=report(PLOTS["stability"], caption="../report/stability.rst", category="Figures"),
        energy=report(PLOTS["energy"], caption="../report/energy.rst", category="Figures"),
        histories=report(PLOTS["histories"], caption="../report/histories.rst", category="Figures"),
    log:
        f"{RESULTS}/logs/plots.log",
    conda:
        "../envs/isfaa.yaml"
    params:
        campaign=CAMPAIGN_FILE,
        results=lambda wc, input: Path(input.summary).parent,
        python=PYTHON,
        root=ROOT,
    shell:
        "MPLBACKEND=Agg PYTHONPATH={params.root:q} {params.python:q} -m isfaa.campaign plots {params.campaign:q}"
        " --results {params.results:q} --summary {input.summary:q} --front {output.front:q}"
        " --stability {output.stability:q} --energy {output.energy:q}"
        " --histories {output.histories:q} > {log:q} 2>&1"
