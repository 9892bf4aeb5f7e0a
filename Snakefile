# isfaa campaigns.  snakemake --cores 2 --config campaign=NAME   (campaigns/NAME.yaml -> results/NAME/)
# Without --config campaign=... the default campaign runs.  See README, section Campaigns.
import sys

sys.path.insert(0, workflow.basedir)  # the isfaa next to this Snakefile, not another install


include: "workflow/rules/common.smk"
include: "workflow/rules/run.smk"
include: "workflow/rules/collect.smk"
include: "workflow/rules/plots.smk"


report: "workflow/report/workflow.rst"


localrules:
    all,
    collect,
    plots,


rule all:
    default_target: True
    input:
        SUMMARY,
        PLOTS.values(),
