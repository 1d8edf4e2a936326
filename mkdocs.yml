site_name: auvtrack
site_description: Trajectory tracking of a REMUS 100 AUV with an adaptive LSSVM controller
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/griffe_values.py:VehicleDefaults
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            show_if_no_docstring: false
            merge_init_into_class: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
nav:
  - Getting started: index.md
  - Paths and guidance: paths.md
  - Controllers: controllers.md
  - Vehicles: vehicles.md
  - Campaigns: campaigns.md
  - LSSVM estimator: lssvm.md
  - Theory: theory.md
  - Reproducing the paper: reproduction.md
  - Reinforcement learning: rl.md
  - Trust and received files: trust.md
  - API reference: api.md
  - Cite: cite.md
