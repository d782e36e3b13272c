# pre-commit hooks run from the project's .venv (make setup): no download at commit time.
#   .venv/bin/pre-commit install     then every `git commit` runs them on the staged files
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format --force-exclude --check
        language: system
        types: [python]
      - id: mypy
        name: mypy (mypy.ini)
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
