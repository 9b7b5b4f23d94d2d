"""Reading user input: the schema of every input file, the defensive YAML and
JSON readers, the one-line errors (``file: key: what was expected``), and the
tuned parameter values given for a study (``params``)."""

from .errors import ConfigError, validate
from .schema import SCHEMAS, ModelFile, Params, StudyConfig, SweepConfig
from .yamlfile import read_json_file, read_yaml_file

__all__ = ["ConfigError", "validate", "SCHEMAS", "ModelFile", "Params", "StudyConfig", "SweepConfig",
           "read_json_file", "read_yaml_file"]
