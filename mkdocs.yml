# The documentation site: `make docs` builds it into site/ (mkdocs build --strict); CI builds it too.
site_name: NPR Anatomy
site_description: Non-photorealistic anatomy illustrations from CT and MRI scans, in Blender
docs_dir: docs
site_dir: site
# Plain .html links, so the built site also reads straight from the disk (file://)
use_directory_urls: false
# The gallery's scratch tiles are not pages
exclude_docs: |
  .gallery-tiles/

# Strict builds fail on a broken link, a missing page or a missing #anchor, not only on missing files
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false          # system fonts: the site makes no requests to font servers
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: blue grey
    accent: deep orange

nav:
  - Home: index.md
  - User guide:
      - Install: user/install.md
      - Importing scans: user/importing.md
      - Looks and styles: user/looks-and-styles.md
      - EEVEE and Cycles: user/eevee.md
      - Labels and cutaways: user/labels-and-cutaways.md
      - Line art (SVG): user/line-art.md
      - Strokes and labels: user/strokes-and-labels.md
      - Meshes (3D printing, web): user/meshes.md
      - Plates on paper: user/plates.md
      - Image-space effects and 3D filters: user/image-space.md
      - The side panel: user/panel.md
      - Config files: user/config-files.md
      - Command line: user/command-line.md
      - Batches and clusters: user/batches.md
      - Bad input: user/bad-input.md
  - Developer guide:
      - Layout: developer/layout.md
      - Adding a style: developer/adding-a-style.md
      - Tests: developer/tests.md
      - Building the extension: developer/building.md
      - Manual checklist: developer/checklist.md
  - Benchmarks: benchmarks.md
  - API reference: reference/api.md

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences:
      # ```mermaid blocks become diagrams (the layout page's pipeline)
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
  - pymdownx.tasklist

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # griffe reads the source statically: nothing is imported, so no bpy is needed to build
          paths: [.]
          options:
            show_source: false
            docstring_style: google
            show_root_heading: false
            members_order: source
            heading_level: 2
