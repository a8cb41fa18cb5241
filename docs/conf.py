# Sphinx configuration of the course site (`make book`). The site is built from a staged copy
# (build/book/src): this folder's pages, the README as readme.md, notebooks/ under lessons/ and
# reports/ under results/, so that every page lives inside Sphinx's source folder. Nothing is executed: myst-nb renders
# the outputs stored in the notebooks, the ones strict nbval checks.
project = "ospace: conversational groups from o-space heatmaps"
author = "the ospace project"
copyright = "the ospace project"
extensions = ["myst_nb"]
nb_execution_mode = "off"
# the exercises' solutions are folded on the site (ospace_lib.course.stage_book tags them hide-input)
nb_code_prompt_show = "Show the solution"
nb_code_prompt_hide = "Hide the solution"
# the explorer's live widget has no saved state to show on a static page: render its text form
nb_mime_priority_overrides = [("html", "application/vnd.jupyter.widget-view+json", None)]
myst_enable_extensions = ["dollarmath", "amsmath"]
# anchors for headings, so that the README's links to its own sections ("#benchmarks") work on the site
myst_heading_anchors = 3
exclude_patterns = ["_build", "**.ipynb_checkpoints", "conf.py"]
html_theme = "alabaster"
html_theme_options = {"page_width": "1180px", "sidebar_width": "250px", "fixed_sidebar": True}
html_title = "ospace course"
html_static_path = []
suppress_warnings = ["myst.header", "mystnb.unknown_mime_type"]
html_use_index = False    # no index entries are written: an empty "Index" page would only mislead
