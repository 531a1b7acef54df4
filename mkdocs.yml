site_name: endoik
site_description: Jacobian inverse kinematics and motion planning of mobile robots in the endogenous configuration space
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
hooks:
  - docs/hooks.py
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: warn
nav:
  - Home: index.md
  - Five-minute start: start.md
  - How-to guides:
      - Planning a manoeuvre: guides/planning.md
      - Scene files: guides/scenes.md
      - Solving from Python: guides/solver.md
      - The command line and your own robot: guides/cli.md
      - Batches and the convergence atlas: guides/atlas.md
      - The exact map, and OMPL: guides/exact.md
      - Mobile manipulators: guides/manipulators.md
  - Concepts:
      - The endogenous configuration space: concepts.md
      - The planner in depth: planning.md
      - Design: design.md
  - The paper:
      - Reproduction: paper-reproduction.md
      - Beyond the paper: beyond.md
  - Benchmarks:
      - Built-in scenes: scenes.md
      - TPCAP parking: tpcap-results.md
      - Performance: benchmarks.md
  - API reference:
      - Solving: reference/solving.md
      - Systems, bases, integrators: reference/model.md
      - Right inverses and augmenting maps: reference/inverses.md
      - Planning: reference/planning.md
      - Mobile manipulators: reference/manipulators.md
      - Errors: reference/errors.md
  - Development: development.md
exclude_docs: |
  hooks.py
