# The checks the README's test command runs, before each commit: `pip install pre-commit && pre-commit install`.
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7  # the version pinned in the test extra
    hooks:
      - id: ruff-check
      - id: ruff-format
        args: [--check]
  - repo: local
    hooks:
      - id: mypy
        name: mypy (configured in pyproject.toml)
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
