"""A headless Chromium for the panel's tests, driven by Selenium through
chromedriver (WebDriver), one order a line on stdin as JSON, one answer a
line on stdout: {"ok": true, "result": ...} or {"ok": false, "error": ...}.

Orders: open {tab, url} (a new tab, or the tab of that name); js {tab, script} (its return value); click {tab,
css}; click_at {tab, css, dx, dy} (pixels from the element's centre); key
{tab, key}; close {tab}; screenshot {tab, path}; errors {tab} (the console's
errors so far); quit.
"""

import json
import sys
import tempfile

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys


def browser(profile: str) -> webdriver.Chrome:
    options = Options()
    options.binary_location = "/usr/bin/chromium"
    # As the machine needs: no sandbox as root, and no background traffic
    # to hosts a closed network refuses.
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1400,1000",
        f"--user-data-dir={profile}",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def centre(driver: webdriver.Chrome, element: object) -> None:
    """Scrolls `element` to the middle of the window, clear of the page's
    sticky header, before a click."""
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", element)


def main() -> None:
    with tempfile.TemporaryDirectory() as profile:
        driver = browser(profile)
        tabs: dict[str, str] = {}
        try:
            for line in sys.stdin:
                order = json.loads(line)
                op = order["op"]
                if op == "quit":
                    break
                try:
                    result = None
                    tab = order.get("tab")
                    if op == "open":
                        if tab in tabs:
                            driver.switch_to.window(tabs[tab])
                        elif tabs:
                            driver.switch_to.new_window("tab")
                        driver.get(order["url"])
                        tabs[tab] = driver.current_window_handle
                    else:
                        driver.switch_to.window(tabs[tab])
                    if op == "js":
                        result = driver.execute_script(order["script"])
                    elif op == "click":
                        element = driver.find_element(By.CSS_SELECTOR, order["css"])
                        centre(driver, element)
                        element.click()
                    elif op == "click_at":
                        element = driver.find_element(By.CSS_SELECTOR, order["css"])
                        centre(driver, element)
                        ActionChains(driver).move_to_element_with_offset(
                            element, order["dx"], order["dy"]
                        ).click().perform()
                    elif op == "key":
                        ActionChains(driver).send_keys(getattr(Keys, order["key"])).perform()
                    elif op == "close":
                        driver.close()
                        del tabs[tab]
                        if tabs:
                            driver.switch_to.window(next(iter(tabs.values())))
                    elif op == "screenshot":
                        driver.save_screenshot(order["path"])
                    elif op == "errors":
                        result = [
                            e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"
                        ]
                    print(json.dumps({"ok": True, "result": result}), flush=True)
                except Exception as e:  # the test is told, and goes on
                    print(json.dumps({"ok": False, "error": repr(e)}), flush=True)
        finally:
            driver.quit()


if __name__ == "__main__":
    main()
