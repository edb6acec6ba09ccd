# The API documentation, built from the docstrings (not published: `mkdocs build --strict` in the
# test suite, tests/test_docs.py, so that a broken reference fails). docs/ holds the studies too.
site_name: mol_torchrl
docs_dir: docs
site_dir: site
nav:
  - Home: README.md
  - Compose the components: composition.md
  - The recipe's flags: flags.md
  - API:
      - mol_torchrl.envs: api/envs.md
      - mol_torchrl.task: api/task.md
      - mol_torchrl.curriculum: api/curriculum.md
      - mol_torchrl.collectors: api/collectors.md
      - mol_torchrl.ppo: api/ppo.md
      - mol_torchrl.run: api/run.md
      - mol_torchrl.reporting: api/reporting.md
      - mol_torchrl.viz: api/viz.md
  - Studies:
      - The comparison: comparison.md
      - The screening: screening.md
      - Robustness: robustness.md
      - Go2: go2.md
      - Throughput: throughput.md
      - Learning: learning.md
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            members_order: source
            docstring_style: google
            docstring_options:
              # "seed, device: as for Curriculum": one line for several parameters, types in the signature
              warn_unknown_params: false
              warn_missing_types: false
validation:  # the studies link the repository's files (benchmarks/, recipes/), checked by tests/test_readme.py
  links:
    not_found: info
    unrecognized_links: info
    absolute_links: info
exclude_docs: |
  hooks.py
