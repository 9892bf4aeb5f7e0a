# The campaign: which file, where results go, its validation and its runs.
# config: campaign=NAME (campaigns/NAME.yaml, default "default"), or campaign_file=PATH
# (name = file stem); results=DIR (default "results") -> DIR/NAME/.
import json
import tempfile
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError
from snakemake.settings.types import DeploymentMethod
from snakemake.utils import validate

from isfaa.campaign.plan import plan_campaign
from isfaa.campaign.schema import CampaignError, campaign_schema, check


def campaign_file():
    if "campaign_file" in config:
        return Path(config["campaign_file"]).resolve()
    path = Path("campaigns") / f"{config.get('campaign', 'default')}.yaml"
    return path if path.is_file() else Path(workflow.basedir) / path


def load_validated(path, name):
    """The campaign, validated against the schema generated from isfaa.params."""
    if not path.is_file():
        raise WorkflowError(f"campaign file '{path}' does not exist")
    data = yaml.safe_load(path.read_text())
    schema = campaign_schema()
    with tempfile.TemporaryDirectory() as tmp:
        schema_file = Path(tmp) / "campaign.schema.json"
        schema_file.write_text(json.dumps(schema))
        try:
            validate(data, str(schema_file), set_default=False)
        except WorkflowError:
            check(data, schema, f"campaign '{name}'")  # the same violation, as one line naming the key
            raise
    try:
        return plan_campaign(data)
    except CampaignError as err:
        raise WorkflowError(f"campaign '{name}': {err}") from None


CAMPAIGN_FILE = campaign_file()
CAMPAIGN = CAMPAIGN_FILE.stem
RESULTS = f"{config.get('results', 'results')}/{CAMPAIGN}"
try:
    RUNS = load_validated(CAMPAIGN_FILE, CAMPAIGN)
except CampaignError as err:
    raise WorkflowError(str(err)) from None
SUMMARY = f"{RESULTS}/summary.csv"
PLOTS = {name: f"{RESULTS}/plots/{name}.png" for name in ("front", "stability", "energy", "histories")}
# every job calls this interpreter (the conda env's with --use-conda) with this source
# tree first on the path
PYTHON = "python" if DeploymentMethod.CONDA in workflow.deployment_settings.deployment_method else sys.executable
ROOT = workflow.basedir
