site_name: Active suspension as exchangeable FMUs
site_description: FMI 2.0 co-simulation components of a 1970s active automobile suspension
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - search.suggest
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The system: system.md
  - Configurations: configurations.md
  - Coupling and accuracy: coupling.md
  - The thesis reproduced: thesis.md
  - Beyond the thesis: beyond.md
  - The whole car: whole-car.md
  - In other tools: other-tools.md
  - Performance: performance.md
  - Sweeps and clusters: sweeps.md
  - Reliability: reliability.md
  - Developing: developing.md
  - Python API: api.md
hooks:
  - cosim/report/site_figures.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            heading_level: 2
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
