<?xml version="1.0" encoding="UTF-8"?>
<rss version="2.0" xmlns:content="http://purl.org/rss/1.0/modules/content/"><channel><title>Studio News</title><link>http://example.org/</link>
<item><guid>a1</guid><title>Rates &amp; markets</title><description>&lt;p&gt;Stocks rose &#8212; 25 points.&lt;/p&gt;</description><link>http://example.org/a1</link><pubDate>Fri, 25 Dec 2026 10:00:00 GMT</pubDate></item>
<item><title>Weather</title><content:encoded><![CDATA[<b>Sunny</b> &amp; warm, Dr. Smith says.]]></content:encoded></item>
</channel></rss>
