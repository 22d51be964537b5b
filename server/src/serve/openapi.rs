//! The OpenAPI 3 document of the REST API, served at `/api/openapi.json`.

pub const DOCUMENT: &str = include_str!("openapi.json");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_document_parses_and_lists_every_route() {
        let doc: serde_json::Value = serde_json::from_str(DOCUMENT).expect("valid JSON");
        let paths = doc["paths"].as_object().expect("paths");
        for route in super::super::ROUTES {
            assert!(paths.contains_key(*route), "{route} is not documented");
        }
    }
}
