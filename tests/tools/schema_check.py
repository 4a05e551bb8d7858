"""Validates JSON instances against a JSON Schema with the `jsonschema` package (Draft 2020-12),
an implementation independent of qcar: the schemas that `qcar schema` and `qcar fit --schema`
publish must accept the files qcar ships and refuse what qcar refuses.

usage: python3 schema_check.py SCHEMA.json INSTANCE.json...
prints one JSON object: {"INSTANCE.json": ["error", ...], ...} (an empty list: valid)
"""

import json
import sys

import jsonschema


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        schema = json.load(f)
    validator_class = jsonschema.validators.validator_for(schema)
    validator_class.check_schema(schema)
    validator = validator_class(schema)
    out = {}
    for path in sys.argv[2:]:
        with open(path, encoding="utf-8") as f:
            instance = json.load(f)
        out[path] = [
            f"at {'/'.join(str(p) for p in e.absolute_path) or '(root)'}: {e.message}"
            for e in validator.iter_errors(instance)
        ]
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
