site_name: Optimus
site_description: >-
  MuJoCo manipulation tasks, a TAMP expert that generates LeRobot datasets, and
  Transformer-GMM policies that imitate it.
docs_dir: docs
site_dir: site
strict: true
hooks:
  - docs/hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths:
            - packages/optimus_envs/src
            - packages/optimus_tamp/src
            - packages/optimus_policy/src
            - src
          options:
            # The packages' docstrings are prose with reST literals, not Google or
            # NumPy sections; parse them as Google so a stray "Args:" still renders.
            docstring_style: google
            show_if_no_docstring: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            # Members are each package's ``__all__``: a name added there is documented.
            show_submodules: false
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true

# The hooks and the generators are the site's tools, not its pages.
exclude_docs: |
  *.py

# Each run folder's markdown is a report a benchmark wrote; the notebook cites them, and
# they are not listed one by one.
not_in_nav: |
  /experiments/runs/**

# Broken links and anchors fail the strict build, as missing docstrings do (docs/hooks.py).
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Environments: envs.md
  - Objects: objects.md
  - TAMP expert: tamp.md
  - Data generation: datagen.md
  - Policies: policies.md
  - Evaluation: evaluation.md
  - Performance: performance.md
  - Benchmarks: benchmarks.md
  - API reference:
      - optimus_envs: api/optimus_envs.md
      - optimus_tamp: api/optimus_tamp.md
      - optimus_policy: api/optimus_policy.md
  - Experiments:
      - experiments/index.md
      - experiments/stack-policy-experiments.md
      - experiments/2026-12-stack-policy-recipes.md
      - experiments/2026-12-22-shelf-tamp.md
