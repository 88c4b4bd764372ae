"""The SPARQL query page (YASGUI, vendored from its npm package) and the service description template.

Package data only: `index.html` and `page.js` are vimantic's; `yasgui.min.js` and `yasgui.min.css` are the
unmodified build of `@zazuko/yasgui` 4.6.2 (MIT, see `LICENSE-yasgui.txt`); `service.ttl` is the static part
of the SPARQL 1.1 Service Description. No build step: the files are served as they are.
"""
