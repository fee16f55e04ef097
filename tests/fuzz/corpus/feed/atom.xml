<?xml version="1.0" encoding="utf-8"?>
<feed xmlns="http://www.w3.org/2005/Atom"><title>Lab notes</title><link href="http://example.org/"/>
<entry><id>urn:uuid:1</id><title>First</title><link rel="alternate" href="http://example.org/1"/><updated>2026-12-25T10:00:00Z</updated><summary type="html">&lt;i&gt;Hello&lt;/i&gt; there.</summary></entry>
<entry><id>urn:uuid:2</id><title type="text">5 &lt; 6</title><content type="xhtml"><div xmlns="http://www.w3.org/1999/xhtml">Only <b>content</b>.</div></content></entry>
</feed>
