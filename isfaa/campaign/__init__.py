"""Campaigns: many runs from one declarative file (``campaigns/NAME.yaml``), run by the
Snakemake workflow (``Snakefile``, ``workflow/rules/``) and collected into one table.

``schema``  JSON schemas generated from ``isfaa.params`` (run parameters, campaign files)
``plan``    a validated campaign -> one ``Run`` (parameters, output path, resources) per job
``collect`` every run.h5 -> ``summary.csv``
``plots``   speed/accuracy front, stability map, energy histories from the table
"""
