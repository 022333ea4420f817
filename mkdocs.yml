site_name: nogo
site_description: Plan a vehicle's path around circular no-go zones; compare reinforcement learning and optimal control.
docs_dir: docs
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios: scenarios.md
  - The judge: judge.md
  - Vehicles: vehicles.md
  - Planners:
      - Pseudo-spectral: planners/ps.md
      - The step vehicle's optimum: planners/step-reference.md
      - Agent + PS: planners/agent-ps.md
  - Agents: agents.md
  - NLP solvers: solvers.md
  - Maps: maps.md
  - Closed loop: closed-loop.md
  - The reproduction: reproduction.md
  - Promises: promises.md
  - Layout: layout.md
  - Derivations:
      - Exact planner: derivations/exact.md
      - Turn-limited path: derivations/turn-limited.md
      - Transcription: derivations/transcription.md
      - PS planner: derivations/ps-planner.md
      - Arc search: derivations/arc-search.md
      - Step reference: derivations/step-reference.md
      - Wrap bound: derivations/wrap-bound.md
  - API: api.md
